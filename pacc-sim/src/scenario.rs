//! Scenario files: one closed-loop episode, described in TOML and validated before anything runs.
//!
//! Every key is documented in the README ("Scenario files"). Unknown keys are errors, and every
//! numeric value is range-checked; an error names the file, the key, the value and the allowed
//! range, so a wrong scenario never starts a run.
//!
//! ```
//! use pacc_sim::scenario::{Scenario, ArmPreset};
//! let s = Scenario::from_toml_str("gait = \"cdc\"\npayload_kg = 2.0\n", "inline.toml").unwrap();
//! assert_eq!(s.gait, pacc_sim::scenario::GaitName::Cdc);
//! let arm = s.arm_impedance();
//! assert_eq!(arm.k_nm_per_rad, [10.0, 10.0, 10.0]); // damped, k2 = 10 for 2 kg
//! assert_eq!(s.arm.preset, ArmPreset::Damped);
//! ```

pub use crate::controller_spec::ControllerSpec;
use crate::keys::range;
pub use crate::keys::KeyError;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

pub use pacc_gait::GaitName;

/// Longest run or study name, in characters.
pub const MAX_NAME_CHARS: usize = 100;

/// Largest seed: TOML integers are signed 64-bit, so seeds (in files and on the command line)
/// are in [0, 2^63 - 1].
pub const MAX_SEED: u64 = i64::MAX as u64;

/// Largest scenario or study file that is read, bytes (the shipped files are under 2 kB).
pub const MAX_INPUT_BYTES: u64 = 1 << 20;

/// A text shortened for an error message: at most 40 characters, quoted.
pub fn shorten(text: &str) -> String {
    const SHOWN: usize = 40;
    if text.chars().count() <= SHOWN {
        format!("{text:?}")
    } else {
        let head: String = text.chars().take(SHOWN).collect();
        format!("{head:?}... ({} bytes)", text.len())
    }
}

/// `text` fit for a one-line message: control characters escaped (`\n`, `\u{1}`), and
/// shortened to `max_chars` characters (with its length in bytes) when longer.
///
/// ```
/// use pacc_sim::scenario::printable;
/// assert_eq!(printable("a\nb", 10), "a\\nb");
/// assert_eq!(printable(&"x".repeat(50), 4), "xxxx... (50 bytes)");
/// ```
pub fn printable(text: &str, max_chars: usize) -> String {
    let mut out = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == max_chars {
            out.push_str(&format!("... ({} bytes)", text.len()));
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// Checks a run or study name: 1 to [`MAX_NAME_CHARS`] letters, digits, `_`, `-`, `.`, not
/// starting with `.`. Such a name is one plain folder name inside the output folder: never
/// `..`, an absolute path, nested folders, a hidden file or control characters.
///
/// ```
/// use pacc_sim::scenario::check_name;
/// assert!(check_name("cc_2.5kg_UD_r0").is_ok());
/// for bad in ["", "..", "../x", "/tmp/x", "a/b", ".hidden", "a\u{1}b"] {
///     assert!(check_name(bad).is_err(), "{bad:?}");
/// }
/// ```
pub fn check_name(name: &str) -> Result<(), NameError> {
    let ok = !name.is_empty()
        && name.chars().count() <= MAX_NAME_CHARS
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    if ok {
        Ok(())
    } else {
        Err(NameError {
            shown: shorten(name),
        })
    }
}

/// A run or study name that cannot be a folder name ([`check_name`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NameError {
    /// The name as shown in messages (quoted, escaped and shortened).
    pub shown: String,
}

impl fmt::Display for NameError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} is not allowed, expected 1 to {MAX_NAME_CHARS} letters, digits, `_`, `-`, `.`, \
             not starting with `.`",
            self.shown
        )
    }
}

impl std::error::Error for NameError {}

/// Reads a scenario or study file: a regular file (a link to one is followed) of at most
/// [`MAX_INPUT_BYTES`], so that `/dev/zero`, a FIFO that nobody writes or a log given by
/// mistake is refused at once instead of blocking or filling the memory.
pub fn read_input_file(path: &Path) -> Result<String, InputFileError> {
    use crate::output::read::{read_text_capped, Links};
    read_text_capped(path, MAX_INPUT_BYTES, Links::Follow).map_err(InputFileError)
}

/// A scenario or study file that could not be read ([`read_input_file`]).
#[derive(Debug)]
pub struct InputFileError(pub crate::output::read::ReadError);

impl fmt::Display for InputFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use crate::output::read::ReadError;
        let why = &self.0;
        match why {
            ReadError::TooLarge { .. } => write!(
                f,
                "the file {why}, which no scenario or study file is; is it the right file?"
            ),
            ReadError::Io(_) => write!(f, "{why}"),
            _ => write!(f, "the file {why}"),
        }
    }
}

impl std::error::Error for InputFileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.0)
    }
}

/// A validated scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Run name (used for the output folder); defaults to the file stem.
    #[serde(default)]
    pub name: String,
    /// Gait: `bdc`, `cdc`, `cc` or `trot`.
    pub gait: GaitName,
    /// Payload mass at the hook, kg, in [0, 10].
    pub payload_kg: f64,
    /// Passive-arm impedance.
    #[serde(default)]
    pub arm: ArmSpec,
    /// Simulated duration, s, in (0, 3600].
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    /// Initial interval discarded from the metrics (standing + gait start + settling), s, in
    /// [0, duration_s).
    #[serde(default = "default_transient")]
    pub transient_s: f64,
    /// Locomotion command.
    #[serde(default)]
    pub command: CommandSpec,
    /// Repetition index (0-based), in [0, 1000).
    #[serde(default)]
    pub repetition: u32,
    /// Seed of sensor noise and initial perturbations; the same seed reproduces a run bit for bit.
    #[serde(default)]
    pub seed: u64,
    /// Simulation settings.
    #[serde(default)]
    pub sim: SimSpec,
    /// The controller: profile and overrides (see [`ControllerSpec`]).
    #[serde(default)]
    pub controller: ControllerSpec,
    /// Sensor noise and initial-state perturbations.
    #[serde(default)]
    pub noise: NoiseSpec,
    /// Output settings.
    #[serde(default)]
    pub output: OutputSpec,
    /// Disturbances during the run (`[[events]]`: pushes, hook impulses, payload changes).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub events: Vec<crate::events::EventSpec>,
}

fn default_duration() -> f64 {
    60.0
}
fn default_transient() -> f64 {
    10.0
}

/// The two arm configurations of the study, or explicit values.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ArmPreset {
    /// D: k = (10, k2, 10) N m/rad, d = (1.0, 1.5, 1.0) N m s/rad.
    #[default]
    Damped,
    /// UD: k = (0.5, k2, 0.1) N m/rad, d = (0.05, 1.5, 0.05) N m s/rad.
    Underdamped,
    /// Explicit `k_nm_per_rad` and `d_nms_per_rad` (both required).
    Custom,
}

impl ArmPreset {
    /// Short label used in run names and tables (`D`, `UD`, `custom`).
    pub fn label(self) -> &'static str {
        match self {
            ArmPreset::Damped => "D",
            ArmPreset::Underdamped => "UD",
            ArmPreset::Custom => "custom",
        }
    }
}

/// Where the arm starts at t = 0 (`arm.start`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ArmStart {
    /// At its static carrying equilibrium under the payload (the payload is not dropped).
    #[default]
    Equilibrium,
    /// At q = 0 (link 3 hanging straight down from a level link 2's end, as the lab's
    /// simulation starts): the arm falls into its equilibrium during the first seconds.
    Zero,
}

impl ArmStart {
    /// The name of scenario files (`equilibrium`, `zero`).
    pub fn name(self) -> &'static str {
        match self {
            ArmStart::Equilibrium => "equilibrium",
            ArmStart::Zero => "zero",
        }
    }
}

/// `[arm]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// `damped` (default), `underdamped` or `custom`.
    #[serde(default)]
    pub preset: ArmPreset,
    /// `equilibrium` (default) or `zero`: the arm's pose at t = 0, before the seeded
    /// perturbation `noise.init_arm_std_rad` is added.
    #[serde(default)]
    pub start: ArmStart,
    /// Explicit stiffness of joints 1..3, N m/rad (required for `custom`, else not allowed).
    #[serde(default, with = "crate::fixed_array")]
    pub k_nm_per_rad: Option<[f64; 3]>,
    /// Explicit damping of joints 1..3, N m s/rad (required for `custom`, else not allowed).
    #[serde(default, with = "crate::fixed_array")]
    pub d_nms_per_rad: Option<[f64; 3]>,
    /// Overrides the payload rule for k2, N m/rad (presets only).
    pub k2_nm_per_rad: Option<f64>,
}

/// Stiffness and damping of the three arm joints.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ArmImpedance {
    /// N m/rad, joints 1..3.
    pub k_nm_per_rad: [f64; 3],
    /// N m s/rad, joints 1..3.
    pub d_nms_per_rad: [f64; 3],
}

/// The protocol's k2 for a payload: 5.0 (0 and 1 kg), 10.0 (2 kg), 25.0 (5 kg), N m/rad.
///
/// The protocol gives no value for no payload; 5.0 is used (as for 1 kg). Between the table's
/// points k2 is interpolated linearly, above 5 kg extrapolated with the last slope (5 N m/rad/kg).
pub fn k2_for_payload(payload_kg: f64) -> f64 {
    const TABLE: [(f64, f64); 4] = [(0.0, 5.0), (1.0, 5.0), (2.0, 10.0), (5.0, 25.0)];
    for w in TABLE.windows(2) {
        let ((m0, k0), (m1, k1)) = (w[0], w[1]);
        if payload_kg <= m1 {
            return k0 + (k1 - k0) * (payload_kg - m0).max(0.0) / (m1 - m0);
        }
    }
    25.0 + 5.0 * (payload_kg - 5.0)
}

/// `[command]` table: the locomotion command (same in every run of the study).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CommandSpec {
    /// Forward velocity in the heading frame, m/s, in [-0.5, 0.5].
    #[serde(default = "default_forward")]
    pub forward_mps: f64,
    /// Lateral velocity, m/s, in [-0.3, 0.3].
    #[serde(default)]
    pub lateral_mps: f64,
    /// Yaw rate, rad/s, in [-0.5, 0.5].
    #[serde(default)]
    pub yaw_rate_radps: f64,
    /// Standing time before the gait starts, s, in [0, 10].
    #[serde(default = "default_stand")]
    pub stand_s: f64,
}
fn default_forward() -> f64 {
    0.1
}
fn default_stand() -> f64 {
    1.0
}
impl Default for CommandSpec {
    fn default() -> Self {
        CommandSpec {
            forward_mps: default_forward(),
            lateral_mps: 0.0,
            yaw_rate_radps: 0.0,
            stand_s: default_stand(),
        }
    }
}

/// `[sim]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSpec {
    /// Physics timestep, s, in [0.0005, 0.005]. The scene's own value is 0.002.
    #[serde(default = "default_timestep")]
    pub timestep_s: f64,
    /// MJCF scene; relative paths resolve against the workspace's `assets/` folder first, then
    /// the current directory.
    #[serde(default = "default_scene")]
    pub scene: PathBuf,
}
fn default_timestep() -> f64 {
    0.002
}
fn default_scene() -> PathBuf {
    PathBuf::from("aliengo_arm.xml")
}
impl Default for SimSpec {
    fn default() -> Self {
        SimSpec {
            timestep_s: default_timestep(),
            scene: default_scene(),
        }
    }
}

/// `[noise]` table: seeded sensor noise (Gaussian, per control tick) and initial perturbations
/// (drawn once per run). Zero everywhere makes every repetition identical.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Leg and arm encoder noise, rad, std, in [0, 0.05].
    #[serde(default = "d_enc")]
    pub encoder_std_rad: f64,
    /// Encoder velocity noise, rad/s, std, in [0, 1].
    #[serde(default = "d_encv")]
    pub encoder_vel_std_radps: f64,
    /// Base angular-velocity (gyro) noise, rad/s, std, in [0, 1].
    #[serde(default = "d_gyro")]
    pub gyro_std_radps: f64,
    /// Base linear-velocity estimate noise, m/s, std, in [0, 1].
    #[serde(default = "d_linvel")]
    pub linvel_std_mps: f64,
    /// Initial base x/y offset, m, std, in [0, 0.05].
    #[serde(default = "d_init_xy")]
    pub init_base_xy_std_m: f64,
    /// Initial yaw offset, rad, std, in [0, 0.2].
    #[serde(default = "d_init_yaw")]
    pub init_yaw_std_rad: f64,
    /// Initial arm joint offsets, rad, std, in [0, 0.2].
    #[serde(default = "d_init_arm")]
    pub init_arm_std_rad: f64,
}
fn d_enc() -> f64 {
    2e-4
}
fn d_encv() -> f64 {
    0.02
}
fn d_gyro() -> f64 {
    0.005
}
fn d_linvel() -> f64 {
    0.005
}
fn d_init_xy() -> f64 {
    0.005
}
fn d_init_yaw() -> f64 {
    0.01
}
fn d_init_arm() -> f64 {
    0.02
}
impl Default for NoiseSpec {
    fn default() -> Self {
        NoiseSpec {
            encoder_std_rad: d_enc(),
            encoder_vel_std_radps: d_encv(),
            gyro_std_radps: d_gyro(),
            linvel_std_mps: d_linvel(),
            init_base_xy_std_m: d_init_xy(),
            init_yaw_std_rad: d_init_yaw(),
            init_arm_std_rad: d_init_arm(),
        }
    }
}

impl NoiseSpec {
    /// No noise and no perturbation.
    pub fn none() -> NoiseSpec {
        NoiseSpec {
            encoder_std_rad: 0.0,
            encoder_vel_std_radps: 0.0,
            gyro_std_radps: 0.0,
            linvel_std_mps: 0.0,
            init_base_xy_std_m: 0.0,
            init_yaw_std_rad: 0.0,
            init_arm_std_rad: 0.0,
        }
    }
}

/// `[output]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Output folder; the run writes `summary.json` and `run.mcap` into `dir/<name>/`.
    #[serde(default = "default_out")]
    pub dir: PathBuf,
    /// Write the MCAP log.
    #[serde(default = "yes")]
    pub mcap: bool,
    /// Write the time-series channels every n-th physics step, in [1, 1000] (5: 100 Hz).
    #[serde(default = "default_scalar_every")]
    pub scalar_every_n_steps: u32,
    /// Write the 3D view (`/tf`, `/scene`) every n-th physics step, in [1, 1000] (10: 50 Hz).
    #[serde(default = "default_scene_every")]
    pub scene_every_n_steps: u32,
}
fn default_out() -> PathBuf {
    PathBuf::from("out")
}
fn yes() -> bool {
    true
}
fn default_scalar_every() -> u32 {
    5
}
fn default_scene_every() -> u32 {
    10
}
impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            dir: default_out(),
            mcap: true,
            scalar_every_n_steps: default_scalar_every(),
            scene_every_n_steps: default_scene_every(),
        }
    }
}

/// A scenario that cannot be run, with the file, key and reason.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    /// The scenario file (or a label for inline text).
    pub file: String,
    /// Dotted key path (`arm.k_nm_per_rad`), empty when the problem is the whole file.
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: `{}`: {}", self.file, self.key, self.message)
        }
    }
}
impl std::error::Error for ScenarioError {}

impl Scenario {
    /// Reads and validates a scenario file.
    pub fn from_file(path: &Path) -> Result<Scenario, ScenarioError> {
        let label = path.display().to_string();
        let text = read_input_file(path).map_err(|why| ScenarioError {
            file: label.clone(),
            key: String::new(),
            message: why.to_string(),
        })?;
        let mut s = Scenario::from_toml_str(&text, &label)?;
        if s.name.is_empty() {
            s.name = path
                .file_stem()
                .map(|x| x.to_string_lossy().into_owned())
                .unwrap_or_else(|| "run".into());
            check_name(&s.name).map_err(|message| ScenarioError {
                file: label.clone(),
                key: "name".into(),
                message: format!(
                    "{message} (the name comes from the file name; set `name` in the file)"
                ),
            })?;
        }
        Ok(s)
    }

    /// Parses and validates scenario text; `label` names it in errors.
    pub fn from_toml_str(text: &str, label: &str) -> Result<Scenario, ScenarioError> {
        let s: Scenario = toml::from_str(text).map_err(|e| {
            let KeyError { key, message } = describe_toml_error(text, &e, allowed_values);
            ScenarioError {
                file: label.to_string(),
                key,
                message,
            }
        })?;
        s.validate()
            .map_err(|KeyError { key, message }| ScenarioError {
                file: label.to_string(),
                key,
                message,
            })?;
        Ok(s)
    }

    /// The controller's tick: the physics step times `controller.control_every_n_steps`, s.
    pub fn control_tick_s(&self) -> f64 {
        self.sim.timestep_s * self.controller.control_every_n_steps as f64
    }

    /// Serialises back to TOML (stored in the log's metadata and the summary).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scenario always serialises")
    }

    /// The arm's stiffness and damping for this scenario (preset + payload rule, or custom).
    pub fn arm_impedance(&self) -> ArmImpedance {
        let k2 = self
            .arm
            .k2_nm_per_rad
            .unwrap_or_else(|| k2_for_payload(self.payload_kg));
        match self.arm.preset {
            ArmPreset::Damped => ArmImpedance {
                k_nm_per_rad: [10.0, k2, 10.0],
                d_nms_per_rad: [1.0, 1.5, 1.0],
            },
            ArmPreset::Underdamped => ArmImpedance {
                k_nm_per_rad: [0.5, k2, 0.1],
                d_nms_per_rad: [0.05, 1.5, 0.05],
            },
            ArmPreset::Custom => ArmImpedance {
                k_nm_per_rad: self.arm.k_nm_per_rad.unwrap_or_default(),
                d_nms_per_rad: self.arm.d_nms_per_rad.unwrap_or_default(),
            },
        }
    }

    /// Checks every value; returns (key, message) for the first problem.
    fn validate(&self) -> Result<(), KeyError> {
        if !self.name.is_empty() {
            check_name(&self.name).map_err(|e| KeyError::new("name", e.to_string()))?;
        }
        if self.seed > MAX_SEED {
            return Err(KeyError::new("seed", seed_range_message(self.seed)));
        }
        range("payload_kg", self.payload_kg, 0.0, 10.0, false)?;
        range("duration_s", self.duration_s, 0.0, 3600.0, true)?;
        range("transient_s", self.transient_s, 0.0, 3600.0, false)?;
        if self.transient_s >= self.duration_s {
            return Err(KeyError::new(
                "transient_s",
                format!(
                    "value {} must be shorter than duration_s = {}",
                    self.transient_s, self.duration_s
                ),
            ));
        }
        if self.duration_s < self.sim.timestep_s {
            return Err(KeyError::new(
                "duration_s",
                format!(
                    "value {} s is shorter than one physics step (sim.timestep_s = {} s)",
                    self.duration_s, self.sim.timestep_s
                ),
            ));
        }
        range(
            "command.forward_mps",
            self.command.forward_mps,
            -0.5,
            0.5,
            false,
        )?;
        range(
            "command.lateral_mps",
            self.command.lateral_mps,
            -0.3,
            0.3,
            false,
        )?;
        range(
            "command.yaw_rate_radps",
            self.command.yaw_rate_radps,
            -0.5,
            0.5,
            false,
        )?;
        range("command.stand_s", self.command.stand_s, 0.0, 10.0, false)?;
        if self.repetition >= 1000 {
            return Err(KeyError::new(
                "repetition",
                format!(
                    "value {} is out of range, expected [0, 999]",
                    self.repetition
                ),
            ));
        }
        range("sim.timestep_s", self.sim.timestep_s, 0.0005, 0.005, false)?;
        if self.sim.scene.as_os_str().is_empty() {
            return Err(KeyError::new("sim.scene", "must name an MJCF file"));
        }
        self.controller
            .build(self.gait, self.control_tick_s())
            .map_err(|KeyError { key, message }| {
                let key = if key.is_empty() {
                    "controller".to_string()
                } else {
                    format!("controller.{key}")
                };
                KeyError { key, message }
            })?;
        for (i, event) in self.events.iter().enumerate() {
            event.validate(i, self.duration_s, self.sim.timestep_s)?;
        }
        let n = &self.noise;
        range("noise.encoder_std_rad", n.encoder_std_rad, 0.0, 0.05, false)?;
        range(
            "noise.encoder_vel_std_radps",
            n.encoder_vel_std_radps,
            0.0,
            1.0,
            false,
        )?;
        range("noise.gyro_std_radps", n.gyro_std_radps, 0.0, 1.0, false)?;
        range("noise.linvel_std_mps", n.linvel_std_mps, 0.0, 1.0, false)?;
        range(
            "noise.init_base_xy_std_m",
            n.init_base_xy_std_m,
            0.0,
            0.05,
            false,
        )?;
        range(
            "noise.init_yaw_std_rad",
            n.init_yaw_std_rad,
            0.0,
            0.2,
            false,
        )?;
        range(
            "noise.init_arm_std_rad",
            n.init_arm_std_rad,
            0.0,
            0.2,
            false,
        )?;
        for (key, v) in [
            (
                "output.scalar_every_n_steps",
                self.output.scalar_every_n_steps,
            ),
            (
                "output.scene_every_n_steps",
                self.output.scene_every_n_steps,
            ),
        ] {
            if !(1..=1000).contains(&v) {
                return Err(KeyError::new(
                    key,
                    format!("value {v} is out of range, expected [1, 1000]"),
                ));
            }
        }
        let a = &self.arm;
        match a.preset {
            ArmPreset::Custom => {
                let (Some(k), Some(d)) = (a.k_nm_per_rad, a.d_nms_per_rad) else {
                    return Err(KeyError::new(
                        "arm",
                        "preset \"custom\" needs both k_nm_per_rad and d_nms_per_rad",
                    ));
                };
                if a.k2_nm_per_rad.is_some() {
                    return Err(KeyError::new(
                        "arm.k2_nm_per_rad",
                        "not allowed with preset \"custom\" (give k_nm_per_rad[1])",
                    ));
                }
                for i in 0..3 {
                    range(&format!("arm.k_nm_per_rad[{i}]"), k[i], 0.0, 1000.0, false)?;
                    range(&format!("arm.d_nms_per_rad[{i}]"), d[i], 0.0, 100.0, false)?;
                }
            }
            _ => {
                if a.k_nm_per_rad.is_some() || a.d_nms_per_rad.is_some() {
                    return Err(KeyError::new(
                        "arm",
                        "k_nm_per_rad / d_nms_per_rad are only allowed with preset \"custom\"",
                    ));
                }
                if let Some(k2) = a.k2_nm_per_rad {
                    range("arm.k2_nm_per_rad", k2, 0.0, 1000.0, true)?;
                }
            }
        }
        Ok(())
    }
}

/// The message of a seed out of [0, [`MAX_SEED`]] (the same for files and the command line).
pub fn seed_range_message(seed: impl fmt::Display) -> String {
    format!("value {seed} is out of range, expected [0, {MAX_SEED}] (2^63 - 1)")
}

/// The key and the message of a TOML parse or type error: the dotted key the error is at
/// (found from its position), the parser's message with the line, and for a value of the wrong
/// type what `allowed(text, key)` says is allowed there.
pub fn describe_toml_error(
    text: &str,
    e: &toml::de::Error,
    allowed: fn(&str, &str) -> Option<String>,
) -> KeyError {
    // The parser quotes the offending text as it is: it may hold line breaks or be huge.
    let mut message = printable(e.message().trim_end(), 300);
    let Some(span) = e.span() else {
        return KeyError::new(String::new(), message);
    };
    let line = text.as_bytes()[..span.start.min(text.len())]
        .iter()
        .filter(|b| **b == b'\n')
        .count()
        + 1;
    let key = key_at(text, span.start)
        .or_else(|| key_token_at(text, span))
        .map(|k| printable(&k, 100))
        .unwrap_or_default();
    if !key.is_empty() {
        if let Some(a) = allowed(text, &key) {
            message = format!("{message}; allowed: {a}");
        }
    }
    KeyError::new(key, format!("{message} (line {line})"))
}

/// The dotted key path (`arm.k_nm_per_rad[1]`) whose key or value covers byte `pos` of `text`,
/// as far as the text parses.
fn key_at(text: &str, pos: usize) -> Option<String> {
    use toml::de::{DeTable, DeValue};
    use toml::Spanned;
    fn walk(value: &DeValue<'_>, pos: usize, path: String, best: &mut Option<String>) {
        let mut visit =
            |key_span: Option<std::ops::Range<usize>>, v: &Spanned<DeValue<'_>>, p: String| {
                let hit = v.span().contains(&pos) || key_span.is_some_and(|k| k.contains(&pos));
                if hit && best.as_ref().is_none_or(|b| p.len() > b.len()) {
                    *best = Some(p.clone());
                }
                walk(v.get_ref(), pos, p, best);
            };
        match value {
            DeValue::Table(t) => {
                for (k, v) in t.iter() {
                    let p = if path.is_empty() {
                        k.get_ref().to_string()
                    } else {
                        format!("{path}.{}", k.get_ref())
                    };
                    visit(Some(k.span()), v, p);
                }
            }
            DeValue::Array(a) => {
                for (i, v) in a.iter().enumerate() {
                    visit(None, v, format!("{path}[{i}]"));
                }
            }
            _ => {}
        }
    }
    let (table, _) = DeTable::parse_recoverable(text);
    let mut best = None;
    walk(
        &DeValue::Table(table.into_inner()),
        pos,
        String::new(),
        &mut best,
    );
    best
}

/// The key written at `span` (e.g. a duplicate key, which the parser cannot place in its
/// table), prefixed by the `[table]` header above it.
fn key_token_at(text: &str, span: std::ops::Range<usize>) -> Option<String> {
    let token = text.get(span.clone())?.trim().trim_matches('"');
    let is_key = !token.is_empty()
        && token
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    if !is_key {
        return None;
    }
    let header = text[..span.start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(['[', ']', ' ']).to_string());
    Some(match header {
        Some(h) if !h.is_empty() => format!("{h}.{token}"),
        _ => token.to_string(),
    })
}

/// What a scenario allows at `key`, learnt from the validation itself: the value is replaced
/// by one of the right type that every range refuses (NaN, 2^32 - 1, an empty text) and the
/// validation's message for that key is kept.
fn allowed_values(text: &str, key: &str) -> Option<String> {
    if key == "seed" {
        return Some(format!("[0, {MAX_SEED}]"));
    }
    let table: toml::Table = toml::from_str(text).ok()?;
    let probes = [
        toml::Value::Float(f64::NAN),
        toml::Value::Integer(i64::from(u32::MAX)),
        toml::Value::String(String::new()),
    ];
    probes.into_iter().find_map(|probe| {
        let mut t = toml::Value::Table(table.clone());
        *value_at_mut(&mut t, key)? = probe;
        let s: Scenario = t.try_into().ok()?;
        match s.validate() {
            Err(KeyError { key: k, message: m }) if k == key => {
                m.find("expected ").map(|i| m[i + 9..].to_string())
            }
            _ => None,
        }
    })
}

/// The value at a dotted key path with array indices (`arm.k_nm_per_rad[1]`).
pub(crate) fn value_at_mut<'a>(
    mut value: &'a mut toml::Value,
    path: &str,
) -> Option<&'a mut toml::Value> {
    for part in path.split('.') {
        let (name, indices) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        value = value.as_table_mut()?.get_mut(name)?;
        for index in indices.split(['[', ']']).filter(|x| !x.is_empty()) {
            value = value
                .as_array_mut()?
                .get_mut(index.parse::<usize>().ok()?)?;
        }
    }
    Some(value)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> ScenarioError {
        Scenario::from_toml_str(text, "t.toml").unwrap_err()
    }

    #[test]
    fn defaults_follow_the_protocol() {
        let s = Scenario::from_toml_str("gait = \"trot\"\npayload_kg = 5\n", "t").unwrap();
        assert_eq!(s.duration_s, 60.0);
        assert_eq!(s.command.forward_mps, 0.1);
        assert_eq!(s.arm_impedance().k_nm_per_rad, [10.0, 25.0, 10.0]);
        let ud = Scenario::from_toml_str(
            "gait = \"cc\"\npayload_kg = 1\n[arm]\npreset = \"underdamped\"\n",
            "t",
        )
        .unwrap();
        let imp = ud.arm_impedance();
        assert_eq!(imp.k_nm_per_rad, [0.5, 5.0, 0.1]);
        assert_eq!(imp.d_nms_per_rad, [0.05, 1.5, 0.05]);
    }

    #[test]
    fn k2_rule() {
        assert_eq!(k2_for_payload(0.0), 5.0);
        assert_eq!(k2_for_payload(1.0), 5.0);
        assert_eq!(k2_for_payload(2.0), 10.0);
        assert_eq!(k2_for_payload(5.0), 25.0);
        assert!((k2_for_payload(3.5) - 17.5).abs() < 1e-12);
        assert!((k2_for_payload(6.0) - 30.0).abs() < 1e-12);
    }

    #[test]
    fn bad_values_name_key_and_range() {
        let e = err("gait = \"walk\"\npayload_kg = 1\n");
        assert_eq!(e.key, "gait");
        assert!(e.message.contains("bdc, cdc, cc, trot"), "{e}");
        let e = err("gait = \"cdc\"\npayload_kg = -1\n");
        assert_eq!(e.key, "payload_kg");
        assert!(e.to_string().contains("t.toml"));
        assert!(e.message.contains("[0, 10]"), "{e}");
        let e = err("gait = \"cdc\"\npayload_kg = 1\nduration_s = 0\n");
        assert_eq!(e.key, "duration_s");
        let e = err("gait = \"cdc\"\npayload_kg = 1\ndurations = 10\n");
        assert!(e.message.contains("durations"), "{e}");
        let e = err("gait = \"cdc\"\npayload_kg = 1\n[arm]\npreset = \"custom\"\n");
        assert_eq!(e.key, "arm");
        let e = err("gait = \"cdc\"\npayload_kg = 1\n[noise]\ngyro_std = 1\n");
        assert!(e.message.contains("gyro_std"), "{e}");
        let e = err("gait = \"cdc\"\n");
        assert!(e.message.contains("payload_kg"), "{e}");
    }

    #[test]
    fn type_errors_and_duplicate_keys_name_the_key_and_the_allowed_values() {
        let e = err("gait = \"cdc\"\npayload_kg = \"heavy\"\n");
        assert_eq!(e.key, "payload_kg");
        assert!(
            e.message
                .contains("expected f64; allowed: [0, 10] (line 2)"),
            "{e}"
        );
        let e = err(
            "gait = \"cdc\"\npayload_kg = 1\n[arm]\npreset = \"custom\"\n\
                     k_nm_per_rad = [1, \"a\", 1]\nd_nms_per_rad = [1, 1, 1]\n",
        );
        assert_eq!(e.key, "arm.k_nm_per_rad[1]");
        assert!(e.message.contains("allowed: [0, 1000]"), "{e}");
        let e = err("gait = \"cdc\"\npayload_kg = 1\nrepetition = 1.5\n");
        assert_eq!(e.key, "repetition");
        assert!(e.message.contains("allowed: [0, 999]"), "{e}");
        let e = err("gait = \"cdc\"\npayload_kg = 1\n[command]\nstand_s = 1\nstand_s = 2\n");
        assert_eq!(e.key, "command.stand_s");
        assert!(e.message.contains("duplicate key (line 5)"), "{e}");
        let e = err("gait = \"cdc\"\npayload_kg = 1\npayload_kg = 2\n");
        assert_eq!(e.key, "payload_kg");
        assert!(e.message.contains("duplicate key (line 3)"), "{e}");
    }

    #[test]
    fn the_seed_range_is_the_same_everywhere() {
        let e = err("gait = \"cdc\"\npayload_kg = 1\nseed = -1\n");
        assert_eq!(e.key, "seed");
        assert!(e.message.contains("[0, 9223372036854775807]"), "{e}");
        let max = format!("gait = \"cdc\"\npayload_kg = 1\nseed = {MAX_SEED}\n");
        assert_eq!(Scenario::from_toml_str(&max, "t").unwrap().seed, MAX_SEED);
        assert!(seed_range_message(u64::MAX).contains("[0, 9223372036854775807]"));
    }

    #[test]
    fn a_duration_shorter_than_one_step_is_refused() {
        let e = err("gait = \"cdc\"\npayload_kg = 1\nduration_s = 0.001\ntransient_s = 0\n");
        assert_eq!(e.key, "duration_s");
        assert!(e.message.contains("shorter than one physics step"), "{e}");
    }

    #[test]
    fn names_stay_one_plain_folder_and_long_ones_are_not_echoed() {
        for bad in [
            "../../x", "/tmp/x", "..", ".", "a/b", "a\u{1}b", ".hidden", "a b",
        ] {
            let e = err(&format!("gait = \"cdc\"\npayload_kg = 1\nname = {bad:?}\n"));
            assert_eq!(e.key, "name", "{bad:?}");
        }
        let long = "x".repeat(500_000);
        let e = err(&format!(
            "gait = \"cdc\"\npayload_kg = 1\nname = \"{long}\"\n"
        ));
        assert_eq!(e.key, "name");
        assert!(e.to_string().len() < 300, "{} bytes", e.to_string().len());
        assert!(e.message.contains("(500000 bytes)"), "{e}");
    }

    #[test]
    fn values_with_line_breaks_or_of_any_length_give_one_short_line() {
        let huge = "d".repeat(100_000);
        for text in [
            "gait = \"cdc\"\npayload_kg = 1\n[arm]\npreset = \"dam\\nped\"\n".to_string(),
            format!("gait = \"cdc\"\npayload_kg = 1\n[arm]\npreset = \"{huge}\"\n"),
            "gait = \"c\\ndc\"\npayload_kg = 1\n".to_string(),
            format!("gait = \"{huge}\"\npayload_kg = 1\n"),
        ] {
            let e = err(&text).to_string();
            assert_eq!(e.lines().count(), 1, "{e}");
            assert!(e.len() < 500, "{} bytes", e.len());
        }
    }

    #[test]
    fn an_endless_input_file_is_refused_after_the_size_limit() {
        let e = Scenario::from_file(Path::new("/dev/zero")).unwrap_err();
        assert!(e.message.contains("is a device, not a regular file"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let big = dir.path().join("big.toml");
        std::fs::write(&big, vec![b'#'; MAX_INPUT_BYTES as usize + 1]).unwrap();
        let e = Scenario::from_file(&big).unwrap_err();
        assert!(e.message.contains("larger than 1048576 bytes"), "{e}");
    }

    /// A FIFO that nobody writes is refused at once (it would block the reader forever).
    #[test]
    fn a_fifo_scenario_is_refused_without_blocking() {
        let dir = tempfile::tempdir().unwrap();
        let fifo = dir.path().join("s.toml");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo with a valid NUL-terminated path.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
        let e = Scenario::from_file(&fifo).unwrap_err();
        assert!(e.message.contains("FIFO"), "{e}");
    }

    #[test]
    fn round_trip() {
        let s = Scenario::from_toml_str("gait = \"bdc\"\npayload_kg = 2\nseed = 7\n", "t").unwrap();
        let back = Scenario::from_toml_str(&s.to_toml(), "t").unwrap();
        assert_eq!(s, back);
    }
}
