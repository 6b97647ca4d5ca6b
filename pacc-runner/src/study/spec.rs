//! Study files: the assessment matrix (gaits x payloads x arm configurations x repetitions) in
//! TOML, validated, and expanded into one [`Scenario`] per run. The arm factor's levels are the
//! presets of `arms` and the points of an `[impedance]` grid ([`super::grid`]).
//!
//! ```
//! use pacc_runner::study::Study;
//! let text = r#"
//! name = "mini"
//! gaits = ["cc", "trot"]
//! payloads_kg = [2.0]
//! arms = ["damped", "underdamped"]
//! repetitions = 2
//! base_seed = 7
//! duration_s = 4.0
//! transient_s = 2.0
//! "#;
//! let study = Study::from_toml_str(text, "mini.toml").unwrap();
//! assert_eq!(study.runs().len(), 8);
//! assert_eq!(study.runs()[0].scenario.name, "cc_2kg_D_r0");
//! assert_eq!(study.runs()[0].scenario.arm_impedance().k_nm_per_rad[1], 10.0);
//! ```

use super::error::StudyError;
use super::grid::{
    explicit_impedance, GridImpedance, GridPoint, ImpedanceGrid, ImpedanceSpec, TargetConverter,
    D_RANGE, K_RANGE,
};
use pacc_sim::episode::resolve_scene;
use pacc_sim::events::MAX_PUSH_N;
use pacc_sim::scenario::{
    check_name, describe_toml_error, read_input_file, ArmPreset, GaitName, KeyError, Scenario,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Keys of a scenario that the matrix sets for every run, so `[base]` may not give them.
const MATRIX_KEYS: [&str; 7] = [
    "name",
    "gait",
    "payload_kg",
    "repetition",
    "seed",
    "duration_s",
    "transient_s",
];

/// Largest number of repetitions (a scenario's `repetition` is at most 999).
pub const MAX_REPETITIONS: u32 = 1000;

/// The study file as written (see `docs/study.md` for every key).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudySpec {
    /// Study name: letters, digits, `_`, `-`, `.`.
    pub name: String,
    /// Gaits, in the order of the run list: `bdc`, `cdc`, `cc`, `trot`.
    pub gaits: Vec<GaitName>,
    /// Payload masses, kg, each in [0, 10].
    pub payloads_kg: Vec<f64>,
    /// Arm presets: `damped` (D) and/or `underdamped` (UD); k2 follows the payload rule.
    /// Absent: both, or none when the study has an `[impedance]` grid
    /// ([`StudySpec::arm_presets`]).
    #[serde(default)]
    pub arms: Option<Vec<ArmPreset>>,
    /// A grid over the arm's stiffness and damping: more levels of the arm factor, after the
    /// presets.
    #[serde(default)]
    pub impedance: Option<ImpedanceSpec>,
    /// Repetitions per condition, in [1, 1000].
    pub repetitions: u32,
    /// Base seed; each run's seed is derived from it and the run's name.
    #[serde(default)]
    pub base_seed: u64,
    /// Simulated time of each run, s, in (0, 3600].
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Transient excluded from the metrics, s, in [0, duration_s).
    #[serde(default = "default_transient")]
    pub transient_s: f64,
    /// Controllers to compare: profile names or named `[controller]` tables (a factor of the
    /// matrix, after the arm). Empty: every run uses `[base.controller]` (default profile).
    #[serde(default)]
    pub controllers: Vec<ControllerEntry>,
    /// Scenario keys shared by every run (any scenario key but the matrix's own).
    #[serde(default)]
    pub base: toml::Table,
    /// Makes the study a push-recovery envelope ([`super::envelope`]): each condition is
    /// pushed in several directions, the largest survived force found by bisection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub push_envelope: Option<PushEnvelopeSpec>,
}

/// A `controllers` table without a string `name`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnnamedController;

impl std::fmt::Display for UnnamedController {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "a controller table needs `name = \"<label>\"`")
    }
}

impl std::error::Error for UnnamedController {}

/// One level of the controller factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ControllerEntry {
    /// A profile by name (`"pacc"`, `"robust"`); the label is the name.
    Profile(String),
    /// `{ name = "label", profile = "...", <any [controller] key> }`: merged over
    /// `[base.controller]`.
    Table(toml::Table),
}

impl ControllerEntry {
    /// The label (run names, tables, report) and the `[controller]` keys of this level.
    fn label_and_table(&self) -> Result<(String, toml::Table), UnnamedController> {
        match self {
            ControllerEntry::Profile(p) => {
                let mut t = toml::Table::new();
                t.insert("profile".into(), toml::Value::String(p.clone()));
                Ok((p.clone(), t))
            }
            ControllerEntry::Table(t) => {
                let mut t = t.clone();
                match t.remove("name") {
                    Some(toml::Value::String(name)) => Ok((name, t)),
                    _ => Err(UnnamedController),
                }
            }
        }
    }
}

impl StudySpec {
    /// The presets of the arm factor: `arms`, else D and UD without an `[impedance]` grid and
    /// none with one.
    pub fn arm_presets(&self) -> Vec<ArmPreset> {
        match (&self.arms, &self.impedance) {
            (Some(arms), _) => arms.clone(),
            (None, None) => vec![ArmPreset::Damped, ArmPreset::Underdamped],
            (None, Some(_)) => Vec::new(),
        }
    }
}

/// One level of the arm factor: a preset or a point of the impedance grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArmLevel {
    /// `damped` (D) or `underdamped` (UD).
    Preset(ArmPreset),
    /// A point of the `[impedance]` grid (its runs use `arm.preset = "custom"`).
    Grid(GridPoint),
}

impl ArmLevel {
    /// The label in run names and tables: `D`, `UD`, or the grid point's (`fr2_z0.3`).
    pub fn label(&self) -> &str {
        match self {
            ArmLevel::Preset(p) => p.label(),
            ArmLevel::Grid(g) => &g.label,
        }
    }

    /// The preset, for a preset level.
    pub fn preset(&self) -> Option<ArmPreset> {
        match self {
            ArmLevel::Preset(p) => Some(*p),
            ArmLevel::Grid(_) => None,
        }
    }

    /// The grid point, for a grid level.
    pub fn grid_point(&self) -> Option<&GridPoint> {
        match self {
            ArmLevel::Preset(_) => None,
            ArmLevel::Grid(g) => Some(g),
        }
    }
}
fn default_duration() -> f64 {
    60.0
}
fn default_transient() -> f64 {
    10.0
}

/// One cell of the matrix without the repetition: gait x payload x arm configuration x
/// controller.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Condition {
    /// Gait name.
    pub gait: GaitName,
    /// Payload mass, kg.
    pub payload_kg: f64,
    /// Arm configuration: a preset or a grid point.
    pub arm: ArmLevel,
    /// The arm's stiffness of joints 1..3 in this condition, N m/rad.
    pub k_nm_per_rad: [f64; 3],
    /// The arm's damping of joints 1..3 in this condition, N m s/rad.
    pub d_nms_per_rad: [f64; 3],
    /// The gait's stride frequency in this condition (its controller's), Hz.
    pub stride_frequency_hz: f64,
    /// The grid's joints whose target frequency was below their gravity floor here and that
    /// have no spring (`impedance.gravity_floor = "clamp"`).
    pub clamped_joints: [bool; 3],
    /// Controller label: the `controllers` entry, or the profile of `[base.controller]`.
    pub controller: String,
    /// Whether the controller is part of the run names (the study lists several).
    #[serde(skip)]
    pub controller_in_name: bool,
}

impl Condition {
    /// `<gait>_<payload>kg_<arm>` (`<arm>`: `D`, `UD` or a grid label): the condition without
    /// the controller; runs that differ only in their controller share their seeds (paired
    /// comparisons).
    pub fn seed_label(&self) -> String {
        format!("{}_{}kg_{}", self.gait, self.payload_kg, self.arm.label())
    }

    /// The run name without the repetition: [`Condition::seed_label`], plus `_<controller>`
    /// when the study compares controllers.
    pub fn label(&self) -> String {
        if self.controller_in_name {
            format!("{}_{}", self.seed_label(), self.controller)
        } else {
            self.seed_label()
        }
    }
}

/// One run of the matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyRun {
    /// Its condition.
    pub condition: Condition,
    /// Repetition index, 0-based.
    pub repetition: u32,
    /// The complete scenario (name `<gait>_<payload>kg_<arm>_r<rep>`, derived seed).
    pub scenario: Scenario,
}

/// A validated study with its expanded run list.
#[derive(Debug, Clone)]
pub struct Study {
    /// The file as parsed.
    pub spec: StudySpec,
    /// The file's text (copied into the output folder).
    pub source_text: String,
    /// The validated `[impedance]` grid, if the study has one.
    pub grid: Option<ImpedanceGrid>,
    runs: Vec<StudyRun>,
    conditions: Vec<Condition>,
    /// The target axes' designs the expansion used (`designs.json` of a study folder).
    designs: TargetConverter,
}

/// The seed of the run `name` in a study with `base_seed`: FNV-1a over both, mixed with
/// SplitMix64, kept below 2^63 (TOML integers are signed). Stable when the matrix grows.
pub fn run_seed(base_seed: u64, name: &str) -> u64 {
    let mut h = fnv1a64(&base_seed.to_le_bytes(), FNV_OFFSET);
    h = fnv1a64(name.as_bytes(), h);
    let mut z = h.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) & (i64::MAX as u64)
}

const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a 64-bit hash of `bytes`, continuing from `state`.
pub(crate) fn fnv1a64(bytes: &[u8], mut state: u64) -> u64 {
    for b in bytes {
        state ^= u64::from(*b);
        state = state.wrapping_mul(0x0000_0100_0000_01b3);
    }
    state
}

impl Study {
    /// Reads, validates and expands a study file.
    pub fn from_file(path: &Path) -> Result<Study, StudyError> {
        let label = path.display().to_string();
        let text = read_input_file(path).map_err(|why| StudyError::File {
            file: label.clone(),
            key: String::new(),
            message: why.to_string(),
        })?;
        Study::from_toml_str(&text, &label)
    }

    /// Parses, validates and expands study text; `label` names it in errors.
    pub fn from_toml_str(text: &str, label: &str) -> Result<Study, StudyError> {
        Study::from_toml_str_with(text, label, TargetConverter::default())
    }

    /// [`Study::from_toml_str`] with the target designs `known` already (those a study folder
    /// recorded): a target axis they cover is converted without the scene.
    pub fn from_toml_str_with(
        text: &str,
        label: &str,
        known: TargetConverter,
    ) -> Result<Study, StudyError> {
        let err = |key: &str, message: String| StudyError::File {
            file: label.to_string(),
            key: key.to_string(),
            message,
        };
        let spec: StudySpec = toml::from_str(text).map_err(|e| {
            let KeyError { key, message } = describe_toml_error(text, &e, |_, _| None);
            err(&key, message)
        })?;
        validate(&spec).map_err(|KeyError { key, message }| err(&key, message))?;
        let grid = spec
            .impedance
            .as_ref()
            .map(ImpedanceGrid::from_spec)
            .transpose()
            .map_err(|KeyError { key, message }| err(&key, message))?;
        let levels =
            controller_levels(&spec).map_err(|KeyError { key, message }| err(&key, message))?;
        check_size(&spec, grid.as_ref(), levels.len()).map_err(|e| err("", e.to_string()))?;
        let mut arm_levels: Vec<ArmLevel> = spec
            .arm_presets()
            .into_iter()
            .map(ArmLevel::Preset)
            .collect();
        if let Some(g) = &grid {
            arm_levels.extend(g.points().into_iter().map(ArmLevel::Grid));
        }
        let mut runs = Vec::new();
        let mut conditions = Vec::new();
        let in_name = levels.len() > 1;
        let mut converter = known;
        for gait in &spec.gaits {
            for &payload_kg in &spec.payloads_kg {
                for arm in &arm_levels {
                    for (controller, table) in &levels {
                        let mut condition = Condition {
                            gait: *gait,
                            payload_kg,
                            arm: arm.clone(),
                            k_nm_per_rad: [0.0; 3],
                            d_nms_per_rad: [0.0; 3],
                            stride_frequency_hz: 0.0,
                            clamped_joints: [false; 3],
                            controller: controller.clone().unwrap_or_default(),
                            controller_in_name: in_name,
                        };
                        // The condition's first scenario gives its stride frequency and, for a
                        // grid point, the scene and payload its impedance is converted for (the
                        // conversion starts from the damped preset's values).
                        if let (ArmLevel::Grid(_), Some(g)) = (arm, &grid) {
                            let start = g.start_impedance(payload_kg);
                            condition.k_nm_per_rad = start.k_nm_per_rad;
                            condition.d_nms_per_rad = start.d_nms_per_rad;
                        }
                        let probe = expand_one(&spec, &condition, table, 0, label)?;
                        condition.stride_frequency_hz = stride_frequency_hz(&probe);
                        let imp = match (arm, &grid) {
                            (ArmLevel::Grid(point), Some(g)) => {
                                let r =
                                    grid_impedance(g, point, &probe, &condition, &mut converter)
                                        .map_err(|KeyError { key, message }| err(&key, message))?;
                                condition.clamped_joints = r.clamped;
                                r.impedance
                            }
                            _ => probe.arm_impedance(),
                        };
                        condition.k_nm_per_rad = imp.k_nm_per_rad;
                        condition.d_nms_per_rad = imp.d_nms_per_rad;
                        for repetition in 0..spec.repetitions {
                            let scenario = expand_one(&spec, &condition, table, repetition, label)?;
                            if controller.is_none() {
                                condition.controller =
                                    scenario.controller.profile.name().to_string();
                            }
                            runs.push(StudyRun {
                                condition: condition.clone(),
                                repetition,
                                scenario,
                            });
                        }
                        conditions.push(condition);
                    }
                }
            }
        }
        Ok(Study {
            spec,
            source_text: text.to_string(),
            grid,
            runs,
            conditions,
            designs: converter,
        })
    }

    /// The target axes' designs as a study folder records them (`None`: the study has none).
    pub fn designs_json(&self) -> Option<String> {
        self.designs.to_json()
    }

    /// Every run, in matrix order: gait, payload, arm (presets, then the grid's points),
    /// controller, repetition (each as listed in the file).
    pub fn runs(&self) -> &[StudyRun] {
        &self.runs
    }

    /// Every condition, in matrix order.
    pub fn conditions(&self) -> &[Condition] {
        &self.conditions
    }

    /// The run called `name`.
    pub fn run(&self, name: &str) -> Option<&StudyRun> {
        self.runs.iter().find(|r| r.scenario.name == name)
    }

    /// Hash of the expanded matrix (every run's complete scenario), 16 hex digits. Two study
    /// files with the same fingerprint produce the same runs.
    pub fn fingerprint(&self) -> String {
        // The JSON of the scenario list, hashed as it is written (never held whole: a large
        // study's would take hundreds of megabytes).
        struct Hasher(u64);
        impl std::io::Write for Hasher {
            fn write(&mut self, bytes: &[u8]) -> std::io::Result<usize> {
                self.0 = fnv1a64(bytes, self.0);
                Ok(bytes.len())
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let scenarios: Vec<&Scenario> = self.runs.iter().map(|r| &r.scenario).collect();
        let mut hasher = Hasher(FNV_OFFSET);
        serde_json::to_writer(&mut hasher, &scenarios).expect("scenarios serialise");
        if let Some(envelope) = &self.spec.push_envelope {
            serde_json::to_writer(&mut hasher, envelope).expect("the envelope serialises");
        }
        format!("{:016x}", hasher.0)
    }
}

/// The largest number of runs a study may have (stated in the README): a study of this size
/// takes about 300 MB to plan, and days of computing on a workstation.
pub const MAX_STUDY_RUNS: u64 = 100_000;

/// A matrix of more than [`MAX_STUDY_RUNS`] runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TooManyRuns {
    /// The number of runs.
    pub runs: u128,
    /// Each factor and its number of levels, in matrix order.
    pub factors: Vec<(&'static str, u64)>,
}

impl std::fmt::Display for TooManyRuns {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let product: Vec<String> = self
            .factors
            .iter()
            .map(|(factor, n)| format!("{n} {factor}"))
            .collect();
        write!(
            f,
            "the matrix has {} runs ({}), more than the {MAX_STUDY_RUNS} a study may have; \
             split it into several studies",
            self.runs,
            product.join(" x ")
        )
    }
}

impl std::error::Error for TooManyRuns {}

/// Refuses a matrix of more than [`MAX_STUDY_RUNS`] runs from the factors' counts, before any
/// run is built; the message names each factor and the product.
fn check_size(
    spec: &StudySpec,
    grid: Option<&ImpedanceGrid>,
    controllers: usize,
) -> Result<(), TooManyRuns> {
    let points = grid.map_or(0, |g| g.axes[0].len() as u64 * g.axes[1].len() as u64);
    let arms = spec.arm_presets().len() as u64 + points;
    let factors = [
        ("gaits", spec.gaits.len() as u64),
        ("payloads", spec.payloads_kg.len() as u64),
        ("arm levels", arms),
        ("controllers", controllers as u64),
        ("repetitions", u64::from(spec.repetitions)),
    ];
    let runs = factors
        .iter()
        .fold(1u128, |p, (_, n)| p.saturating_mul(u128::from(*n)));
    if runs > u128::from(MAX_STUDY_RUNS) {
        return Err(TooManyRuns {
            runs,
            factors: factors.to_vec(),
        });
    }
    Ok(())
}

/// The `[push_envelope]` table of a study file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushEnvelopeSpec {
    /// Push directions, evenly spaced in the horizontal plane, in [4, 72] (8).
    #[serde(default = "default_directions")]
    pub directions: u32,
    /// When the push starts, s, in [transient_s, duration_s).
    pub start_s: f64,
    /// How long it lasts, s, in (0, 2].
    pub duration_s: f64,
    /// Largest force tried, N, in (0, 1000].
    pub max_force_n: f64,
    /// Width of the final bisection interval, N, in (0, max_force_n].
    pub resolution_n: f64,
    /// Window after the push measured in each probe's summary, s (5); the run must last it.
    #[serde(default = "default_after")]
    pub after_s: f64,
}

fn default_directions() -> u32 {
    8
}
fn default_after() -> f64 {
    pacc_sim::events::DEFAULT_AFTER_S
}

impl PushEnvelopeSpec {
    /// Checks the table against the study's run length; the error names the first key out of
    /// range.
    pub fn validate(&self, duration_s: f64, transient_s: f64) -> Result<(), KeyError> {
        let bad = |k: &str, v: f64, allowed: String| {
            Err(KeyError::new(
                format!("push_envelope.{k}"),
                format!("value {v} is out of range, expected {allowed}"),
            ))
        };
        if !(4..=72).contains(&self.directions) {
            return bad("directions", self.directions as f64, "[4, 72]".into());
        }
        if !(self.start_s.is_finite() && self.start_s >= transient_s && self.start_s < duration_s) {
            return bad(
                "start_s",
                self.start_s,
                format!("[transient_s = {transient_s}, duration_s = {duration_s})"),
            );
        }
        if !(self.duration_s.is_finite() && self.duration_s > 0.0 && self.duration_s <= 2.0) {
            return bad("duration_s", self.duration_s, "(0, 2]".into());
        }
        if !(self.max_force_n.is_finite()
            && self.max_force_n > 0.0
            && self.max_force_n <= MAX_PUSH_N)
        {
            return bad(
                "max_force_n",
                self.max_force_n,
                format!("(0, {MAX_PUSH_N}]"),
            );
        }
        if !(self.resolution_n.is_finite()
            && self.resolution_n > 0.0
            && self.resolution_n <= self.max_force_n)
        {
            return bad(
                "resolution_n",
                self.resolution_n,
                format!("(0, max_force_n = {}]", self.max_force_n),
            );
        }
        let end_s = self.start_s + self.duration_s + self.after_s;
        if !(self.after_s.is_finite() && self.after_s > 0.0 && end_s <= duration_s + 1e-9) {
            return bad(
                "after_s",
                self.after_s,
                format!(
                    "(0, {}] (the push and its window must end within duration_s = {duration_s})",
                    duration_s - self.start_s - self.duration_s
                ),
            );
        }
        Ok(())
    }

    /// Direction `k`, degrees counter-clockwise from +x.
    pub fn direction_deg(&self, k: u32) -> f64 {
        360.0 * k as f64 / self.directions as f64
    }

    /// Probes of one bisection at most: the maximum, then halvings down to the resolution.
    pub fn max_probes(&self) -> u32 {
        1 + (self.max_force_n / self.resolution_n)
            .log2()
            .ceil()
            .max(0.0) as u32
    }
}

/// Checks the matrix keys; the error names the first key with a problem.
fn validate(spec: &StudySpec) -> Result<(), KeyError> {
    let bad = |key: String, message: String| Err(KeyError::new(key, message));
    check_name(&spec.name).map_err(|e| KeyError::new("name", e.to_string()))?;
    if spec.gaits.is_empty() {
        return bad("gaits".into(), "needs at least one gait".into());
    }
    for (i, g) in spec.gaits.iter().enumerate() {
        if spec.gaits[..i].contains(g) {
            return bad(format!("gaits[{i}]"), format!("{g:?} is listed twice"));
        }
    }
    if spec.payloads_kg.is_empty() {
        return bad("payloads_kg".into(), "needs at least one payload".into());
    }
    for (i, &p) in spec.payloads_kg.iter().enumerate() {
        if !(p.is_finite() && (0.0..=10.0).contains(&p)) {
            return bad(
                format!("payloads_kg[{i}]"),
                format!("value {p} is out of range, expected [0, 10]"),
            );
        }
        if spec.payloads_kg[..i].contains(&p) {
            return bad(format!("payloads_kg[{i}]"), format!("{p} is listed twice"));
        }
    }
    let arms = spec.arm_presets();
    if arms.is_empty() && spec.impedance.is_none() {
        return bad(
            "arms".into(),
            "needs at least one arm configuration (or an [impedance] grid)".into(),
        );
    }
    for (i, a) in arms.iter().enumerate() {
        if *a == ArmPreset::Custom {
            return bad(
                format!("arms[{i}]"),
                "\"custom\" is not a study configuration, expected \"damped\" or \"underdamped\""
                    .into(),
            );
        }
        if arms[..i].contains(a) {
            return bad(format!("arms[{i}]"), format!("{a:?} is listed twice"));
        }
    }
    if !(1..=MAX_REPETITIONS).contains(&spec.repetitions) {
        return bad(
            "repetitions".into(),
            format!(
                "value {} is out of range, expected [1, {MAX_REPETITIONS}]",
                spec.repetitions
            ),
        );
    }
    if !(spec.duration_s.is_finite() && spec.duration_s > 0.0 && spec.duration_s <= 3600.0) {
        return bad(
            "duration_s".into(),
            format!(
                "value {} is out of range, expected (0, 3600]",
                spec.duration_s
            ),
        );
    }
    if !(spec.transient_s.is_finite()
        && spec.transient_s >= 0.0
        && spec.transient_s < spec.duration_s)
    {
        return bad(
            "transient_s".into(),
            format!(
                "value {} is out of range, expected [0, duration_s = {})",
                spec.transient_s, spec.duration_s
            ),
        );
    }
    for key in MATRIX_KEYS {
        if spec.base.contains_key(key) {
            return bad(
                format!("base.{key}"),
                "is set by the matrix, give it at the top level of the study file (or not at all)"
                    .into(),
            );
        }
    }
    if let Some(toml::Value::Table(arm)) = spec.base.get("arm") {
        if arm.contains_key("preset") {
            return bad(
                "base.arm.preset".into(),
                "is set by the matrix, use `arms` or `[impedance]`".into(),
            );
        }
        if spec.impedance.is_some() {
            for key in ["k2_nm_per_rad", "k_nm_per_rad", "d_nms_per_rad"] {
                if arm.contains_key(key) {
                    return bad(
                        format!("base.arm.{key}"),
                        "is set by the matrix in a study with an [impedance] grid; give the \
                         joints outside the grid in `impedance.joint1` .. `joint3`"
                            .into(),
                    );
                }
            }
        }
    }
    if let Some(toml::Value::Table(out)) = spec.base.get("output") {
        if out.contains_key("dir") {
            return bad(
                "base.output.dir".into(),
                "is set by `sweep --out` (runs go to <out>/runs/<name>/)".into(),
            );
        }
    }
    if let Some(envelope) = &spec.push_envelope {
        envelope.validate(spec.duration_s, spec.transient_s)?;
        if spec.repetitions != 1 {
            return bad(
                "repetitions".into(),
                format!(
                    "value {} is not allowed in a [push_envelope] study, expected 1 (each \
                     direction's bisection is one sequence of runs)",
                    spec.repetitions
                ),
            );
        }
        if spec.base.contains_key("events") {
            return bad(
                "base.events".into(),
                "is set by the [push_envelope] table in an envelope study".into(),
            );
        }
    }
    Ok(())
}

/// The problem `message` at `key`.
fn key_error(key: String, message: String) -> KeyError {
    KeyError::new(key, message)
}

/// A level of the controller factor: its label (none: the base's profile) and its
/// `[controller]` keys.
type ControllerLevel = (Option<String>, toml::Table);

/// The levels of the controller factor: (label, `[controller]` keys merged over the base's).
/// A study without `controllers` has one level without a label (taken from the base's profile).
fn controller_levels(spec: &StudySpec) -> Result<Vec<ControllerLevel>, KeyError> {
    if spec.controllers.is_empty() {
        return Ok(vec![(None, toml::Table::new())]);
    }
    let mut levels: Vec<ControllerLevel> = Vec::new();
    for (i, entry) in spec.controllers.iter().enumerate() {
        let key = format!("controllers[{i}]");
        let (name, table) = entry
            .label_and_table()
            .map_err(|e| KeyError::new(key.clone(), e.to_string()))?;
        if name.is_empty()
            || !name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || "-.".contains(c))
        {
            return Err(key_error(
                key,
                format!("label {name:?} is not allowed, expected letters, digits, `-`, `.`"),
            ));
        }
        if levels
            .iter()
            .any(|(l, _)| l.as_deref() == Some(name.as_str()))
        {
            return Err(key_error(key, format!("label {name:?} is listed twice")));
        }
        levels.push((Some(name), table));
    }
    Ok(levels)
}

/// Merges `over` into `base`, table by table (values of `over` win).
fn merge_tables(base: &mut toml::Table, over: &toml::Table) {
    for (k, v) in over {
        match (base.get_mut(k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_tables(b, o),
            _ => {
                base.insert(k.clone(), v.clone());
            }
        }
    }
}

/// The table `[base.<key>]` of a run's scenario, created when absent.
fn sub_table<'t>(
    table: &'t mut toml::Table,
    key: &str,
    label: &str,
) -> Result<&'t mut toml::Table, StudyError> {
    match table
        .entry(key)
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
    {
        toml::Value::Table(t) => Ok(t),
        _ => Err(StudyError::File {
            file: label.to_string(),
            key: format!("base.{key}"),
            message: "must be a table".into(),
        }),
    }
}

/// The scenario of one run: `[base]` plus the matrix's keys, validated like a scenario file.
fn expand_one(
    spec: &StudySpec,
    condition: &Condition,
    controller: &toml::Table,
    repetition: u32,
    label: &str,
) -> Result<Scenario, StudyError> {
    let name = format!("{}_r{repetition}", condition.label());
    let mut table = spec.base.clone();
    let seed = run_seed(
        spec.base_seed,
        &format!("{}_r{repetition}", condition.seed_label()),
    );
    if !controller.is_empty() {
        merge_tables(sub_table(&mut table, "controller", label)?, controller);
    }
    table.insert("name".into(), toml::Value::String(name.clone()));
    table.insert(
        "gait".into(),
        toml::Value::String(condition.gait.to_string()),
    );
    table.insert(
        "payload_kg".into(),
        toml::Value::Float(condition.payload_kg),
    );
    table.insert("duration_s".into(), toml::Value::Float(spec.duration_s));
    table.insert("transient_s".into(), toml::Value::Float(spec.transient_s));
    table.insert(
        "repetition".into(),
        toml::Value::Integer(i64::from(repetition)),
    );
    table.insert(
        "seed".into(),
        toml::Value::Integer(i64::try_from(seed).expect("seeds are below 2^63")),
    );
    let arm = sub_table(&mut table, "arm", label)?;
    let preset = match condition.arm {
        ArmLevel::Preset(ArmPreset::Damped) => "damped",
        ArmLevel::Preset(ArmPreset::Underdamped) => "underdamped",
        ArmLevel::Preset(ArmPreset::Custom) | ArmLevel::Grid(_) => "custom",
    };
    arm.insert("preset".into(), toml::Value::String(preset.into()));
    if let ArmLevel::Grid(_) = condition.arm {
        let list = |v: [f64; 3]| toml::Value::Array(v.map(toml::Value::Float).to_vec());
        arm.insert("k_nm_per_rad".into(), list(condition.k_nm_per_rad));
        arm.insert("d_nms_per_rad".into(), list(condition.d_nms_per_rad));
    }
    let text = toml::to_string(&table).map_err(|e| StudyError::File {
        file: label.to_string(),
        key: "base".into(),
        message: e.to_string(),
    })?;
    Scenario::from_toml_str(&text, label).map_err(|e| StudyError::File {
        file: label.to_string(),
        key: if e.key.is_empty() {
            "base".into()
        } else {
            format!("base.{}", e.key)
        },
        message: format!("{} (run {name})", e.message),
    })
}

/// The stride frequency of a scenario's gait under its controller, Hz.
pub(crate) fn stride_frequency_hz(scenario: &Scenario) -> f64 {
    scenario
        .controller
        .resolved(scenario.gait, scenario.control_tick_s())
        .ok()
        .and_then(|c| c.gait.frequency_hz)
        .expect("a validated scenario resolves its gait's frequency")
}

/// The springs and dampers of a grid point in one condition: the explicit values, or the
/// targets converted with the arm's linear model for the condition's scene and payload. Errors
/// name the grid's axis key, the value, the condition and the allowed range.
fn grid_impedance(
    grid: &ImpedanceGrid,
    point: &GridPoint,
    scenario: &Scenario,
    condition: &Condition,
    converter: &mut TargetConverter,
) -> Result<GridImpedance, KeyError> {
    let values = grid.joint_values(point, condition.payload_kg, condition.stride_frequency_hz);
    let keys = grid.kind.keys();
    let at = format!(
        "value {} (with {} = {}) for {} at {} kg",
        point.values[0], keys[1], point.values[1], condition.gait, condition.payload_kg
    );
    let axis_key = format!("impedance.{}", keys[0]);
    let result = match explicit_impedance(&values) {
        Some(impedance) => GridImpedance {
            impedance,
            clamped: [false; 3],
        },
        None => {
            let scene = resolve_scene(&scenario.sim.scene);
            if !scene.exists()
                && converter.needs_scene(&scene, scenario, &values, grid.gravity_floor)
            {
                return Err(key_error(
                    "base.sim.scene".into(),
                    format!(
                        "file {} not found (target axes are converted with the scene)",
                        scene.display()
                    ),
                ));
            }
            converter
                .convert(&scene, scenario, &values, grid.gravity_floor)
                .map_err(|why| KeyError::new(axis_key.clone(), format!("{at}: {why}")))?
        }
    };
    let imp = result.impedance;
    for j in 0..3 {
        for (name, v, bounds, unit) in [
            ("k", imp.k_nm_per_rad[j], K_RANGE, "N m/rad"),
            ("d", imp.d_nms_per_rad[j], D_RANGE, "N m s/rad"),
        ] {
            if !bounds.contains(v) {
                return Err(key_error(
                    axis_key,
                    format!(
                        "{at} gives {name}{} = {v} {unit}, out of range, expected {bounds}; \
                         narrow the axis",
                        j + 1
                    ),
                ));
            }
        }
    }
    Ok(result)
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINI: &str = "name = \"m\"\ngaits = [\"cdc\"]\npayloads_kg = [1, 5]\nrepetitions = 2\n";

    fn err(text: &str) -> (String, String) {
        match Study::from_toml_str(text, "s.toml").unwrap_err() {
            StudyError::File { key, message, .. } => (key, message),
            e => panic!("unexpected {e}"),
        }
    }

    #[test]
    fn expansion_order_names_and_k2() {
        let s = Study::from_toml_str(MINI, "s.toml").unwrap();
        let names: Vec<&str> = s.runs().iter().map(|r| r.scenario.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "cdc_1kg_D_r0",
                "cdc_1kg_D_r1",
                "cdc_1kg_UD_r0",
                "cdc_1kg_UD_r1",
                "cdc_5kg_D_r0",
                "cdc_5kg_D_r1",
                "cdc_5kg_UD_r0",
                "cdc_5kg_UD_r1"
            ]
        );
        assert_eq!(s.conditions().len(), 4);
        let ud5 = &s.runs()[6].scenario;
        assert_eq!(ud5.arm_impedance().k_nm_per_rad, [0.5, 25.0, 0.1]);
        assert_eq!(ud5.duration_s, 60.0);
        assert_eq!(ud5.repetition, 0);
    }

    #[test]
    fn seeds_and_fingerprint_are_deterministic() {
        let a = Study::from_toml_str(MINI, "a").unwrap();
        let b = Study::from_toml_str(MINI, "b").unwrap();
        assert_eq!(a.fingerprint(), b.fingerprint());
        let other = MINI.replace("repetitions = 2", "repetitions = 2\nbase_seed = 1");
        let c = Study::from_toml_str(&other, "c").unwrap();
        assert_ne!(a.fingerprint(), c.fingerprint());
        assert_ne!(a.runs()[0].scenario.seed, c.runs()[0].scenario.seed);
        assert_eq!(run_seed(3, "x"), run_seed(3, "x"));
        assert!(run_seed(u64::MAX, "y") < 1 << 63);
    }

    #[test]
    fn base_keys_reach_every_run() {
        let text = format!("{MINI}[base]\ncommand.forward_mps = 0.2\noutput.mcap = false\n");
        let s = Study::from_toml_str(&text, "s").unwrap();
        assert!(s
            .runs()
            .iter()
            .all(|r| r.scenario.command.forward_mps == 0.2));
        assert!(s.runs().iter().all(|r| !r.scenario.output.mcap));
    }

    #[test]
    fn bad_files_name_the_key() {
        assert_eq!(err(&MINI.replace("\"cdc\"", "\"walk\"")).0, "gaits");
        assert_eq!(err(&MINI.replace("[1, 5]", "[1, 11]")).0, "payloads_kg[1]");
        assert_eq!(err(&MINI.replace("[1, 5]", "[1, 1]")).0, "payloads_kg[1]");
        assert_eq!(err(&MINI.replace("= 2\n", "= 0\n")).0, "repetitions");
        let (key, msg) = err(&format!("{MINI}colour = 1\n"));
        assert!(
            key == "colour" && msg.contains("unknown field"),
            "{key} {msg}"
        );
        assert_eq!(err(&format!("{MINI}[base]\nseed = 3\n")).0, "base.seed");
        let (key, msg) = err(&format!("{MINI}[base]\ncommand.forward_mps = 3\n"));
        assert_eq!(key, "base.command.forward_mps");
        assert!(msg.contains("[-0.5, 0.5]"), "{msg}");
        assert_eq!(err(&format!("{MINI}arms = [\"custom\"]\n")).0, "arms[0]");
        assert_eq!(
            err(&format!("{MINI}duration_s = 5\ntransient_s = 5\n")).0,
            "transient_s"
        );
    }

    const GRID: &str =
        "name = \"g\"\ngaits = [\"cc\", \"trot\"]\npayloads_kg = [2]\nrepetitions = 1\n\
        [impedance]\njoints = [1, 3]\nk_nm_per_rad = [1, 10]\n\
        d_nms_per_rad = { from = 0.1, to = 1, n = 3, scale = \"log\" }\n";

    #[test]
    fn an_impedance_grid_is_a_factor_of_custom_arms() {
        let s = Study::from_toml_str(GRID, "g.toml").unwrap();
        // No presets unless `arms` is given: 2 gaits x 1 payload x 2 x 3 points.
        assert_eq!(s.runs().len(), 12);
        assert_eq!(s.conditions().len(), 12);
        let names: Vec<&str> = s.runs()[..6]
            .iter()
            .map(|r| r.scenario.name.as_str())
            .collect();
        assert_eq!(
            names,
            [
                "cc_2kg_k1_d0.1_r0",
                "cc_2kg_k1_d0.316_r0",
                "cc_2kg_k1_d1_r0",
                "cc_2kg_k10_d0.1_r0",
                "cc_2kg_k10_d0.316_r0",
                "cc_2kg_k10_d1_r0"
            ]
        );
        let run = &s.runs()[1];
        assert_eq!(run.scenario.arm.preset, ArmPreset::Custom);
        let imp = run.scenario.arm_impedance();
        assert_eq!(imp.k_nm_per_rad, [1.0, 10.0, 1.0]);
        assert_eq!(imp.d_nms_per_rad, [0.316228, 1.5, 0.316228]);
        let c = &run.condition;
        assert_eq!(c.k_nm_per_rad, imp.k_nm_per_rad);
        assert_eq!(c.d_nms_per_rad, imp.d_nms_per_rad);
        assert_eq!(c.stride_frequency_hz, 0.4); // pacc's crawl timing
        assert_eq!(s.runs()[6].condition.stride_frequency_hz, 1.4);
        let g = c.arm.grid_point().unwrap();
        assert_eq!(
            (g.index, g.k_nm_per_rad(), g.d_nms_per_rad()),
            ([0, 1], Some(1.0), Some(0.316228))
        );
        // The run's scenario is self-contained: it reads back as the same scenario.
        let back = Scenario::from_toml_str(&run.scenario.to_toml(), "back").unwrap();
        assert_eq!(back, run.scenario);
        // Presets and grid together: presets first.
        let both = GRID.replace("repetitions = 1", "repetitions = 2\narms = [\"damped\"]");
        let s2 = Study::from_toml_str(&both, "g.toml").unwrap();
        assert_eq!(s2.runs().len(), 2 * 7 * 2);
        assert_eq!(s2.runs()[0].scenario.name, "cc_2kg_D_r0");
        assert_eq!(s2.runs()[2].scenario.name, "cc_2kg_k1_d0.1_r0");
        assert_eq!(s2.conditions()[0].k_nm_per_rad, [10.0, 10.0, 10.0]);
        // A grid run keeps its seed when presets are added (seeds hash the run's name).
        assert_eq!(s2.runs()[2].scenario.seed, s.runs()[0].scenario.seed);
        assert_ne!(s.runs()[0].scenario.seed, s.runs()[1].scenario.seed);
    }

    #[test]
    fn grid_seeds_are_paired_across_controllers() {
        let text = GRID.replace(
            "repetitions = 1",
            "repetitions = 1\ncontrollers = [\"pacc\", \"robust\"]",
        );
        let s = Study::from_toml_str(&text, "g.toml").unwrap();
        assert_eq!(s.runs().len(), 24);
        let (a, b) = (&s.runs()[0], &s.runs()[1]);
        assert_eq!(a.scenario.name, "cc_2kg_k1_d0.1_pacc_r0");
        assert_eq!(b.scenario.name, "cc_2kg_k1_d0.1_robust_r0");
        assert_eq!(a.scenario.seed, b.scenario.seed);
        assert_eq!(a.condition.seed_label(), "cc_2kg_k1_d0.1");
    }

    #[test]
    fn bad_grid_studies_name_the_key() {
        let (key, msg) = err(&GRID.replace("[1, 10]", "[1, 1e4]"));
        assert_eq!(key, "impedance.k_nm_per_rad[1]");
        assert!(
            msg.contains("value 10000 is out of range, expected [0, 1000]"),
            "{msg}"
        );
        let (key, msg) = err(&format!("{GRID}colour = 1\n"));
        assert_eq!(key, "impedance.colour");
        assert!(msg.contains("unknown field"), "{msg}");
        let (key, msg) = err(&GRID.replace("[1, 10]", "[1, \"a\"]"));
        assert_eq!(key, "impedance.k_nm_per_rad[1]");
        assert!(msg.contains("line 7"), "{msg}");
        let base = GRID.replace("[impedance]", "[base.arm]\nk2_nm_per_rad = 5\n[impedance]");
        assert_eq!(err(&base).0, "base.arm.k2_nm_per_rad");
        let no_presets = GRID.replace("repetitions = 1", "repetitions = 1\narms = []");
        assert_eq!(
            Study::from_toml_str(&no_presets, "g").unwrap().runs().len(),
            12
        );
        let (key, _) = err(&MINI.replace("repetitions = 2", "repetitions = 2\narms = []"));
        assert_eq!(key, "arms");
    }
}
