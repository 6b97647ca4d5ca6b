//! The arm's impedance as a factor of the study: `[impedance]`, a grid of springs and dampers
//! applied alike to some of the arm's joints, given either directly (stiffness x damping) or
//! as targets (natural frequency, absolute or relative to the gait's stride frequency, x damping
//! ratio) that are turned into springs and dampers per gait and payload.
//!
//! ```
//! use pacc_runner::study::grid::{GridKind, ImpedanceGrid, ImpedanceSpec};
//! let spec: ImpedanceSpec = toml::from_str(
//!     "joints = [1, 3]\nk_nm_per_rad = [2, 10]\n\
//!      d_nms_per_rad = { from = 0.1, to = 1, n = 3, scale = \"log\" }\n",
//! )
//! .unwrap();
//! let grid = ImpedanceGrid::from_spec(&spec).unwrap();
//! assert_eq!(grid.kind, GridKind::Impedance);
//! let labels: Vec<String> = grid.points().into_iter().map(|p| p.label).collect();
//! assert_eq!(labels, ["k2_d0.1", "k2_d0.316", "k2_d1", "k10_d0.1", "k10_d0.316", "k10_d1"]);
//! ```

use pacc_sim::scenario::{k2_for_payload, ArmImpedance, KeyError, Scenario};
use serde::{Deserialize, Deserializer, Serialize};
use std::collections::HashMap;
use std::fmt;
use std::path::Path;

/// Most values of one axis.
pub const MAX_AXIS_VALUES: usize = 100;

/// Significant digits of the values a range generates and of the springs and dampers
/// converted from targets (short decimals: they read well in the run's scenario and survive
/// every JSON and TOML round trip exactly).
pub const STORED_DIGITS: i32 = 6;

/// Significant digits of a value in a grid label.
pub const LABEL_DIGITS: i32 = 3;

/// Allowed stiffness, N m/rad (as in a scenario's `arm.k_nm_per_rad`).
pub const K_RANGE: Bounds = Bounds::closed(0.0, 1000.0);
/// Allowed damping, N m s/rad (as in a scenario's `arm.d_nms_per_rad`).
pub const D_RANGE: Bounds = Bounds::closed(0.0, 100.0);
/// Allowed natural frequency, Hz.
pub const FREQUENCY_HZ_RANGE: Bounds = Bounds::open_closed(0.0, 20.0);
/// Allowed ratio of natural frequency to stride frequency.
pub const FREQUENCY_RATIO_RANGE: Bounds = Bounds::open_closed(0.0, 40.0);
/// Allowed damping ratio.
pub const DAMPING_RATIO_RANGE: Bounds = Bounds::closed(0.0, 10.0);

/// The damped preset's stiffness of joints 1 and 3, N m/rad (joint 2's follows the payload
/// rule, [`k2_for_payload`]).
pub const DAMPED_K13_NM_PER_RAD: f64 = 10.0;
/// The damped preset's damping, N m s/rad.
pub const DAMPED_D_NMS_PER_RAD: [f64; 3] = [1.0, 1.5, 1.0];

/// An interval of allowed values.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower end.
    pub lo: f64,
    /// Upper end (always included).
    pub hi: f64,
    /// Whether `lo` is excluded.
    pub lo_open: bool,
}

impl Bounds {
    const fn closed(lo: f64, hi: f64) -> Bounds {
        Bounds {
            lo,
            hi,
            lo_open: false,
        }
    }
    const fn open_closed(lo: f64, hi: f64) -> Bounds {
        Bounds {
            lo,
            hi,
            lo_open: true,
        }
    }

    /// Whether `v` is a finite number inside the interval.
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (if self.lo_open {
                v > self.lo
            } else {
                v >= self.lo
            })
            && v <= self.hi
    }
}

impl fmt::Display for Bounds {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let l = if self.lo_open { "(" } else { "[" };
        write!(f, "{l}{}, {}]", self.lo, self.hi)
    }
}

/// `[impedance]` as written (every key: `docs/study.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceSpec {
    /// The joints the grid sets (1, 2, 3), default `[1, 3]`.
    #[serde(default = "default_joints")]
    pub joints: Vec<u8>,
    /// Stiffness axis, N m/rad (with `d_nms_per_rad`).
    pub k_nm_per_rad: Option<Axis>,
    /// Damping axis, N m s/rad (with `k_nm_per_rad`).
    pub d_nms_per_rad: Option<Axis>,
    /// Natural-frequency axis, Hz (with `damping_ratio`).
    pub frequency_hz: Option<Axis>,
    /// Axis of natural frequency / stride frequency (with `damping_ratio`).
    pub frequency_ratio: Option<Axis>,
    /// Damping-ratio axis (with `frequency_hz` or `frequency_ratio`).
    pub damping_ratio: Option<Axis>,
    /// Joint 2's stiffness follows the payload rule (default true when joint 2 is not in
    /// `joints`).
    pub k2_rule: Option<bool>,
    /// A target frequency below the one gravity alone gives a joint: an error (`error`,
    /// default) or the softest spring, k = 0, with the damper of the target damping ratio at
    /// that frequency (`clamp`). Target axes only.
    pub gravity_floor: Option<GravityFloor>,
    /// Joint 1's spring and damper when the grid does not set it (default: the damped preset's).
    pub joint1: Option<FixedJoint>,
    /// Joint 2's, when the grid does not set it (default: the payload rule and 1.5 N m s/rad).
    pub joint2: Option<FixedJoint>,
    /// Joint 3's, when the grid does not set it (default: the damped preset's).
    pub joint3: Option<FixedJoint>,
}

fn default_joints() -> Vec<u8> {
    vec![1, 3]
}

/// The spring and damper of a joint outside the grid; an absent value keeps its default.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FixedJoint {
    /// Stiffness, N m/rad, in [0, 1000].
    pub k_nm_per_rad: Option<f64>,
    /// Damping, N m s/rad, in [0, 100].
    pub d_nms_per_rad: Option<f64>,
}

/// What a target below a joint's gravity floor does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum GravityFloor {
    /// The study file is refused, naming the joint, the target and the lowest reachable
    /// frequency.
    #[default]
    Error,
    /// The joint gets no spring (k = 0: the lowest frequency it can have) and the damper of the
    /// target damping ratio at that frequency.
    Clamp,
}

/// One axis of the grid: listed values, or a range.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum Axis {
    /// The values, in grid order.
    List(Vec<f64>),
    /// `{ from = .., to = .., n = .., scale = "linear" | "log" }`.
    Range(AxisRange),
}

impl<'de> Deserialize<'de> for Axis {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Axis, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Axis;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(
                    "a list of numbers or a range { from = .., to = .., n = .., scale = \
                     \"linear\" | \"log\" }",
                )
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<Axis, A::Error> {
                Vec::<f64>::deserialize(serde::de::value::SeqAccessDeserializer::new(seq))
                    .map(Axis::List)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, map: A) -> Result<Axis, A::Error> {
                AxisRange::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(Axis::Range)
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// `n` values from `from` to `to` (both included), evenly spaced on a linear or a log scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisRange {
    /// First value.
    pub from: f64,
    /// Last value, above `from`.
    pub to: f64,
    /// Number of values, in [2, 100].
    pub n: u32,
    /// Spacing, default `linear`.
    #[serde(default)]
    pub scale: AxisScale,
}

/// The spacing of a range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum AxisScale {
    /// Equal differences.
    #[default]
    Linear,
    /// Equal ratios (both ends above 0).
    Log,
}

/// What the grid's two axes are.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GridKind {
    /// Stiffness (N m/rad) x damping (N m s/rad).
    Impedance,
    /// Natural frequency (Hz) x damping ratio.
    Frequency,
    /// Natural frequency / stride frequency x damping ratio.
    FrequencyRatio,
}

impl GridKind {
    /// The study-file keys of the two axes.
    pub fn keys(self) -> [&'static str; 2] {
        match self {
            GridKind::Impedance => ["k_nm_per_rad", "d_nms_per_rad"],
            GridKind::Frequency => ["frequency_hz", "damping_ratio"],
            GridKind::FrequencyRatio => ["frequency_ratio", "damping_ratio"],
        }
    }

    /// The label prefixes of the two axes (`k10_d1`, `f1.5_z0.3`, `fr2_z0.3`).
    pub fn prefixes(self) -> [&'static str; 2] {
        match self {
            GridKind::Impedance => ["k", "d"],
            GridKind::Frequency => ["f", "z"],
            GridKind::FrequencyRatio => ["fr", "z"],
        }
    }

    /// Axis titles with units, for figures and tables.
    pub fn titles(self) -> [&'static str; 2] {
        match self {
            GridKind::Impedance => ["stiffness k (N m/rad)", "damping d (N m s/rad)"],
            GridKind::Frequency => ["natural frequency f_n (Hz)", "damping ratio ζ"],
            GridKind::FrequencyRatio => ["f_n / stride frequency", "damping ratio ζ"],
        }
    }

    /// Whether the axes are targets converted with the arm's linear model.
    pub fn is_target(self) -> bool {
        self != GridKind::Impedance
    }

    fn bounds(self) -> [Bounds; 2] {
        match self {
            GridKind::Impedance => [K_RANGE, D_RANGE],
            GridKind::Frequency => [FREQUENCY_HZ_RANGE, DAMPING_RATIO_RANGE],
            GridKind::FrequencyRatio => [FREQUENCY_RATIO_RANGE, DAMPING_RATIO_RANGE],
        }
    }
}

/// One point of the grid: a level of the arm factor.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// Short stable label (run names, tables): e.g. `fr2_z0.3`, `k10_d1`.
    pub label: String,
    /// What the values are.
    pub kind: GridKind,
    /// Position along the two axes (0-based, in the order given).
    pub index: [usize; 2],
    /// The values of the two axes.
    pub values: [f64; 2],
}

impl GridPoint {
    /// The stiffness of the grid's joints, N m/rad (stiffness x damping grids).
    pub fn k_nm_per_rad(&self) -> Option<f64> {
        (self.kind == GridKind::Impedance).then_some(self.values[0])
    }

    /// The damping of the grid's joints, N m s/rad (stiffness x damping grids).
    pub fn d_nms_per_rad(&self) -> Option<f64> {
        (self.kind == GridKind::Impedance).then_some(self.values[1])
    }

    /// The target natural frequency, Hz: the `frequency_hz` value, or the `frequency_ratio`
    /// value times `stride_frequency_hz`.
    pub fn frequency_hz(&self, stride_frequency_hz: f64) -> Option<f64> {
        match self.kind {
            GridKind::Impedance => None,
            GridKind::Frequency => Some(self.values[0]),
            GridKind::FrequencyRatio => Some(self.values[0] * stride_frequency_hz),
        }
    }

    /// The target frequency ratio (natural / stride frequency).
    pub fn frequency_ratio(&self, stride_frequency_hz: f64) -> Option<f64> {
        match self.kind {
            GridKind::Impedance => None,
            GridKind::Frequency => Some(self.values[0] / stride_frequency_hz),
            GridKind::FrequencyRatio => Some(self.values[0]),
        }
    }

    /// The target damping ratio.
    pub fn damping_ratio(&self) -> Option<f64> {
        self.kind.is_target().then_some(self.values[1])
    }
}

/// The setting of one joint: a spring and a damper, or a target the arm's linear model turns
/// into them (the simulation library's own type).
pub use pacc_sim::arm_model::JointSetting as JointValue;

/// A validated `[impedance]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct ImpedanceGrid {
    /// What the axes are.
    pub kind: GridKind,
    /// The values of both axes, in the order given.
    pub axes: [Vec<f64>; 2],
    /// Which joints (0-based) the grid sets.
    pub joints: [bool; 3],
    /// Whether joint 2's stiffness follows the payload rule.
    pub k2_rule: bool,
    /// Springs and dampers of the other joints, where given.
    pub fixed: [FixedJoint; 3],
    /// What a target below a joint's gravity floor does.
    pub gravity_floor: GravityFloor,
}

/// `v` rounded to `digits` significant digits (the nearest double to that decimal).
pub fn round_significant(v: f64, digits: i32) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let exponent = digits - 1 - v.abs().log10().floor() as i32;
    if exponent >= 0 {
        let scale = 10f64.powi(exponent);
        (v * scale).round() / scale
    } else {
        let scale = 10f64.powi(-exponent);
        (v / scale).round() * scale
    }
}

/// A grid value in a label: [`LABEL_DIGITS`] significant digits, trailing zeros dropped
/// (`2`, `0.316`, `12.5`, `1000`).
pub fn label_number(v: f64) -> String {
    let r = round_significant(v, LABEL_DIGITS);
    if r == 0.0 {
        return "0".into();
    }
    let decimals = (LABEL_DIGITS - 1 - r.abs().log10().floor() as i32).max(0) as usize;
    let text = format!("{r:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// The first problem: its key and message.
type Problem = KeyError;

/// The problem `message` at `key`.
fn problem(key: String, message: String) -> Problem {
    KeyError::new(key, message)
}

fn out_of_range(key: &str, v: f64, bounds: Bounds) -> Problem {
    KeyError::new(key, format!("value {v} is out of range, expected {bounds}"))
}

impl Axis {
    /// The axis's values (a range expanded, its values rounded to [`STORED_DIGITS`]), checked
    /// against `bounds`; `key` is the axis's dotted key for the errors.
    pub fn values(&self, key: &str, bounds: Bounds) -> Result<Vec<f64>, Problem> {
        let values = match self {
            Axis::List(values) => {
                if values.is_empty() {
                    return Err(problem(key.into(), "needs at least one value".into()));
                }
                if values.len() > MAX_AXIS_VALUES {
                    return Err(problem(
                        key.into(),
                        format!(
                            "has {} values, expected at most {MAX_AXIS_VALUES}",
                            values.len()
                        ),
                    ));
                }
                for (i, &v) in values.iter().enumerate() {
                    if !bounds.contains(v) {
                        return Err(out_of_range(&format!("{key}[{i}]"), v, bounds));
                    }
                    if values[..i].contains(&v) {
                        return Err(problem(
                            format!("{key}[{i}]"),
                            format!("{v} is listed twice"),
                        ));
                    }
                }
                values.clone()
            }
            Axis::Range(r) => {
                for (part, v) in [("from", r.from), ("to", r.to)] {
                    if !bounds.contains(v) {
                        return Err(out_of_range(&format!("{key}.{part}"), v, bounds));
                    }
                }
                if r.to <= r.from {
                    return Err(problem(
                        format!("{key}.to"),
                        format!(
                            "value {} is out of range, expected above from = {}",
                            r.to, r.from
                        ),
                    ));
                }
                if !(2..=MAX_AXIS_VALUES as u32).contains(&r.n) {
                    return Err(problem(
                        format!("{key}.n"),
                        format!(
                            "value {} is out of range, expected [2, {MAX_AXIS_VALUES}] (a \
                             single value: a list of one)",
                            r.n
                        ),
                    ));
                }
                if r.scale == AxisScale::Log && r.from <= 0.0 {
                    return Err(problem(
                        format!("{key}.from"),
                        format!(
                            "value {} is out of range, expected above 0 with scale = \"log\"",
                            r.from
                        ),
                    ));
                }
                let last = f64::from(r.n - 1);
                (0..r.n)
                    .map(|i| {
                        let t = f64::from(i) / last;
                        let v = match r.scale {
                            AxisScale::Linear => r.from + (r.to - r.from) * t,
                            AxisScale::Log => r.from * (r.to / r.from).powf(t),
                        };
                        match i {
                            0 => r.from,
                            i if i == r.n - 1 => r.to,
                            _ => round_significant(v, STORED_DIGITS),
                        }
                    })
                    .collect()
            }
        };
        // Every value needs its own label.
        for (i, &v) in values.iter().enumerate() {
            if let Some(&w) = values[..i]
                .iter()
                .find(|w| label_number(**w) == label_number(v))
            {
                return Err(problem(
                    key.into(),
                    format!(
                        "values {w} and {v} have the same label {:?} ({LABEL_DIGITS} significant \
                         digits); space them further apart",
                        label_number(v)
                    ),
                ));
            }
        }
        Ok(values)
    }
}

impl ImpedanceGrid {
    /// Validates `[impedance]`; errors name the key (below `impedance.`), the value and the
    /// allowed range.
    pub fn from_spec(spec: &ImpedanceSpec) -> Result<ImpedanceGrid, Problem> {
        let key = |k: &str| format!("impedance.{k}");
        if spec.joints.is_empty() {
            return Err(problem(
                key("joints"),
                "needs at least one joint (1, 2, 3)".into(),
            ));
        }
        let mut joints = [false; 3];
        for (i, &j) in spec.joints.iter().enumerate() {
            if !(1..=3).contains(&j) {
                return Err(problem(
                    format!("impedance.joints[{i}]"),
                    format!("value {j} is out of range, expected 1, 2 or 3"),
                ));
            }
            if joints[usize::from(j - 1)] {
                return Err(problem(
                    format!("impedance.joints[{i}]"),
                    format!("joint {j} is listed twice"),
                ));
            }
            joints[usize::from(j - 1)] = true;
        }
        let explicit = [
            ("k_nm_per_rad", &spec.k_nm_per_rad),
            ("d_nms_per_rad", &spec.d_nms_per_rad),
        ];
        let target = [
            ("frequency_hz", &spec.frequency_hz),
            ("frequency_ratio", &spec.frequency_ratio),
            ("damping_ratio", &spec.damping_ratio),
        ];
        let given = |axes: &[(&'static str, &Option<Axis>)]| -> Vec<&'static str> {
            axes.iter()
                .filter(|(_, a)| a.is_some())
                .map(|(k, _)| *k)
                .collect()
        };
        let (explicit_keys, target_keys) = (given(&explicit), given(&target));
        if let (Some(e), Some(t)) = (explicit_keys.first(), target_keys.first()) {
            return Err(problem(
                key(t),
                format!(
                    "cannot be combined with `{e}`: give k_nm_per_rad and d_nms_per_rad, or \
                     frequency_hz / frequency_ratio and damping_ratio"
                ),
            ));
        }
        let (kind, axes) = if !explicit_keys.is_empty() {
            (
                GridKind::Impedance,
                [&spec.k_nm_per_rad, &spec.d_nms_per_rad],
            )
        } else if !target_keys.is_empty() {
            if spec.frequency_hz.is_some() && spec.frequency_ratio.is_some() {
                return Err(problem(
                    key("frequency_ratio"),
                    "cannot be combined with `frequency_hz`: give one frequency axis".into(),
                ));
            }
            if spec.frequency_ratio.is_some() {
                (
                    GridKind::FrequencyRatio,
                    [&spec.frequency_ratio, &spec.damping_ratio],
                )
            } else {
                (
                    GridKind::Frequency,
                    [&spec.frequency_hz, &spec.damping_ratio],
                )
            }
        } else {
            return Err(problem(
                "impedance".into(),
                "needs two axes: k_nm_per_rad and d_nms_per_rad, or frequency_hz / \
                 frequency_ratio and damping_ratio"
                    .into(),
            ));
        };
        let keys = kind.keys();
        let bounds = kind.bounds();
        let mut values: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for a in 0..2 {
            let Some(axis) = axes[a] else {
                let other = keys[1 - a];
                let missing = match (kind, a) {
                    (GridKind::Impedance, _) | (_, 1) => keys[a],
                    _ => "frequency_hz or frequency_ratio",
                };
                return Err(problem(
                    key(keys[a]),
                    format!(
                        "missing: the grid is the product of two axes, `{other}` needs \
                         `{missing}`"
                    ),
                ));
            };
            values[a] = axis.values(&key(keys[a]), bounds[a])?;
        }
        let k2_rule = match (joints[1], spec.k2_rule) {
            (true, Some(true)) => {
                return Err(problem(
                    key("k2_rule"),
                    "value true is not allowed: joint 2 is in `joints`, so the grid sets its \
                     stiffness; expected false (or leave it out)"
                        .into(),
                ))
            }
            (true, _) => false,
            (false, rule) => rule.unwrap_or(true),
        };
        if spec.gravity_floor.is_some() && !kind.is_target() {
            return Err(problem(
                key("gravity_floor"),
                "applies to target axes only (frequency_hz, frequency_ratio); remove it".into(),
            ));
        }
        let fixed_spec = [spec.joint1, spec.joint2, spec.joint3];
        let mut fixed = [FixedJoint::default(); 3];
        for j in 0..3 {
            let name = format!("joint{}", j + 1);
            let Some(f) = fixed_spec[j] else {
                if j == 1 && !joints[1] && !k2_rule {
                    return Err(problem(
                        key("joint2.k_nm_per_rad"),
                        "missing: with k2_rule = false joint 2 needs its stiffness".into(),
                    ));
                }
                continue;
            };
            if joints[j] {
                return Err(problem(
                    key(&name),
                    format!(
                        "joint {} is set by the grid (`joints`): remove this table",
                        j + 1
                    ),
                ));
            }
            if let Some(k) = f.k_nm_per_rad {
                let k_key = key(&format!("{name}.k_nm_per_rad"));
                if !K_RANGE.contains(k) {
                    return Err(out_of_range(&k_key, k, K_RANGE));
                }
                if j == 1 && k2_rule {
                    return Err(problem(
                        k_key,
                        "cannot be combined with k2_rule = true (the payload rule sets k2); \
                         set k2_rule = false"
                            .into(),
                    ));
                }
            } else if j == 1 && !k2_rule {
                return Err(problem(
                    key("joint2.k_nm_per_rad"),
                    "missing: with k2_rule = false joint 2 needs its stiffness".into(),
                ));
            }
            if let Some(d) = f.d_nms_per_rad {
                if !D_RANGE.contains(d) {
                    return Err(out_of_range(
                        &key(&format!("{name}.d_nms_per_rad")),
                        d,
                        D_RANGE,
                    ));
                }
            }
            fixed[j] = f;
        }
        Ok(ImpedanceGrid {
            kind,
            axes: values,
            joints,
            k2_rule,
            fixed,
            gravity_floor: spec.gravity_floor.unwrap_or_default(),
        })
    }

    /// Every point, in grid order: the first axis outer, the second inner.
    pub fn points(&self) -> Vec<GridPoint> {
        let [p0, p1] = self.kind.prefixes();
        let mut out = Vec::new();
        for (i, &a) in self.axes[0].iter().enumerate() {
            for (j, &b) in self.axes[1].iter().enumerate() {
                out.push(GridPoint {
                    label: format!("{p0}{}_{p1}{}", label_number(a), label_number(b)),
                    kind: self.kind,
                    index: [i, j],
                    values: [a, b],
                });
            }
        }
        out
    }

    /// The spring and damper of a joint outside the grid (`joint` 0-based): as given, else the
    /// damped preset's (joint 2's stiffness: the payload rule).
    pub fn fixed_joint(&self, joint: usize, payload_kg: f64) -> (f64, f64) {
        let f = self.fixed[joint];
        let k_default = if joint == 1 {
            k2_for_payload(payload_kg)
        } else {
            DAMPED_K13_NM_PER_RAD
        };
        (
            f.k_nm_per_rad.unwrap_or(k_default),
            f.d_nms_per_rad.unwrap_or(DAMPED_D_NMS_PER_RAD[joint]),
        )
    }

    /// The damped preset's springs and dampers with the fixed joints' values: where the
    /// conversion of targets starts.
    pub fn start_impedance(&self, payload_kg: f64) -> ArmImpedance {
        let mut imp = ArmImpedance {
            k_nm_per_rad: [
                DAMPED_K13_NM_PER_RAD,
                k2_for_payload(payload_kg),
                DAMPED_K13_NM_PER_RAD,
            ],
            d_nms_per_rad: DAMPED_D_NMS_PER_RAD,
        };
        for j in (0..3).filter(|j| !self.joints[*j]) {
            (imp.k_nm_per_rad[j], imp.d_nms_per_rad[j]) = self.fixed_joint(j, payload_kg);
        }
        imp
    }

    /// The settings of the three joints at `point`, for a run with `payload_kg` and a gait of
    /// `stride_frequency_hz`.
    pub fn joint_values(
        &self,
        point: &GridPoint,
        payload_kg: f64,
        stride_frequency_hz: f64,
    ) -> [JointValue; 3] {
        std::array::from_fn(|j| {
            if !self.joints[j] {
                let (k, d) = self.fixed_joint(j, payload_kg);
                return JointValue::Explicit {
                    k_nm_per_rad: k,
                    d_nms_per_rad: d,
                };
            }
            match self.kind {
                GridKind::Impedance => JointValue::Explicit {
                    k_nm_per_rad: point.values[0],
                    d_nms_per_rad: point.values[1],
                },
                _ => JointValue::Target {
                    frequency_hz: point
                        .frequency_hz(stride_frequency_hz)
                        .expect("a target grid"),
                    damping_ratio: point.values[1],
                },
            }
        })
    }
}

/// The springs and dampers of settings that are all explicit; `None` when one is a target.
pub fn explicit_impedance(values: &[JointValue; 3]) -> Option<ArmImpedance> {
    let mut imp = ArmImpedance {
        k_nm_per_rad: [0.0; 3],
        d_nms_per_rad: [0.0; 3],
    };
    for (j, v) in values.iter().enumerate() {
        match *v {
            JointValue::Explicit {
                k_nm_per_rad,
                d_nms_per_rad,
            } => {
                imp.k_nm_per_rad[j] = k_nm_per_rad;
                imp.d_nms_per_rad[j] = d_nms_per_rad;
            }
            JointValue::Target { .. } => return None,
        }
    }
    Some(imp)
}

/// A grid point's springs and dampers in one condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridImpedance {
    /// The springs and dampers of the three joints.
    pub impedance: ArmImpedance,
    /// The targeted joints whose target was below their gravity floor and that got no spring
    /// (`gravity_floor = "clamp"`).
    pub clamped: [bool; 3],
}

/// The design of a set of target frequencies, for every damping ratio: for one frequency the
/// springs (and so the equilibrium and the inertias) do not depend on the damping ratio, and each
/// damper is proportional to it (`d = 2 zeta w I`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub(crate) struct UnitDesign {
    k_nm_per_rad: [f64; 3],
    d_per_damping_ratio: [f64; 3],
    clamped: [bool; 3],
}

/// Why targets could not be turned into springs and dampers.
#[derive(Debug)]
pub enum TargetConversionError {
    /// The design refused the targets (a negative spring, a value out of range, the scene).
    Design(pacc_sim::arm_model::ImpedanceDesignError),
    /// The scene could not be configured to damp a clamped joint.
    Plant(pacc_sim::plant::PlantError),
    /// The arm could not be linearised to damp a clamped joint.
    Linearisation(pacc_sim::arm_model::ArmLinearisationError),
}

impl fmt::Display for TargetConversionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TargetConversionError::Design(e) => write!(f, "{e}"),
            TargetConversionError::Plant(e) => write!(f, "{e}"),
            TargetConversionError::Linearisation(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for TargetConversionError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            TargetConversionError::Design(e) => Some(e),
            TargetConversionError::Plant(e) => Some(e),
            TargetConversionError::Linearisation(e) => Some(e),
        }
    }
}

/// Turns targets into springs and dampers with the arm's linear model
/// ([`pacc_sim::arm_model::impedance_for_settings`]), remembering the designs made (a study
/// converts the same frequencies for many damping ratios, gaits and controllers). A study
/// folder records them (`designs.json`), so that reading the folder again (a report, a
/// resumed sweep, a merge) takes the recorded designs instead of building MuJoCo models.
#[derive(Debug, Clone, Default)]
pub struct TargetConverter {
    designs: HashMap<String, UnitDesign>,
}

impl TargetConverter {
    /// A converter that knows the designs of a `designs.json` ([`TargetConverter::to_json`]);
    /// a text that does not parse gives no designs (they are made again).
    pub fn from_json(text: &str) -> Self {
        let designs: Vec<(String, UnitDesign)> = serde_json::from_str(text).unwrap_or_default();
        TargetConverter {
            designs: designs.into_iter().collect(),
        }
    }

    /// The designs made or known, as `designs.json` holds them (sorted by key); `None` when
    /// there are none.
    pub fn to_json(&self) -> Option<String> {
        let mut designs: Vec<(&String, &UnitDesign)> = self.designs.iter().collect();
        designs.sort_by(|a, b| a.0.cmp(b.0));
        (!designs.is_empty())
            .then(|| serde_json::to_string_pretty(&designs).expect("designs serialise") + "\n")
    }

    /// Whether converting `values` for `scenario` needs the scene (no design is known).
    pub fn needs_scene(
        &self,
        scene: &Path,
        scenario: &Scenario,
        values: &[JointValue; 3],
        floor: GravityFloor,
    ) -> bool {
        !self
            .designs
            .contains_key(&design_key(scene, scenario, values, floor))
    }

    /// The springs and dampers of `values` for the scene and payload of `scenario` (whose arm
    /// impedance is where the design starts); targets' springs and dampers are rounded to
    /// [`STORED_DIGITS`] significant digits, explicit values kept as given.
    pub fn convert(
        &mut self,
        scene: &Path,
        scenario: &Scenario,
        values: &[JointValue; 3],
        floor: GravityFloor,
    ) -> Result<GridImpedance, TargetConversionError> {
        let key = design_key(scene, scenario, values, floor);
        let design = match self.designs.get(&key) {
            Some(d) => *d,
            None => {
                let d = unit_design(scene, scenario, unit_settings(values), floor)?;
                self.designs.insert(key, d);
                d
            }
        };
        let mut impedance = ArmImpedance {
            k_nm_per_rad: [0.0; 3],
            d_nms_per_rad: [0.0; 3],
        };
        for (j, v) in values.iter().enumerate() {
            (impedance.k_nm_per_rad[j], impedance.d_nms_per_rad[j]) = match *v {
                JointValue::Explicit {
                    k_nm_per_rad,
                    d_nms_per_rad,
                } => (k_nm_per_rad, d_nms_per_rad),
                JointValue::Target { damping_ratio, .. } => (
                    round_significant(design.k_nm_per_rad[j], STORED_DIGITS),
                    round_significant(design.d_per_damping_ratio[j] * damping_ratio, STORED_DIGITS),
                ),
            };
        }
        Ok(GridImpedance {
            impedance,
            clamped: design.clamped,
        })
    }
}

/// `values` with every target at damping ratio 1: each design is made there, and the dampers
/// scale with the ratio.
fn unit_settings(values: &[JointValue; 3]) -> [JointValue; 3] {
    values.map(|v| match v {
        JointValue::Target { frequency_hz, .. } => JointValue::Target {
            frequency_hz,
            damping_ratio: 1.0,
        },
        explicit => explicit,
    })
}

/// The key of a design: the scene, the payload, the impedance the design starts from, the
/// unit settings and the gravity floor.
fn design_key(
    scene: &Path,
    scenario: &Scenario,
    values: &[JointValue; 3],
    floor: GravityFloor,
) -> String {
    format!(
        "{} {} {:?} {:?} {floor:?}",
        scene.display(),
        scenario.payload_kg,
        scenario.arm_impedance(),
        unit_settings(values)
    )
}

/// The design of `settings` (every target at damping ratio 1); a target below its joint's
/// gravity floor is clamped (no spring) when `floor` says so.
fn unit_design(
    scene: &Path,
    scenario: &Scenario,
    mut settings: [pacc_sim::arm_model::JointSetting; 3],
    floor: GravityFloor,
) -> Result<UnitDesign, TargetConversionError> {
    use pacc_sim::arm_model::{
        impedance_for_settings, linearise_arm, ImpedanceDesignError, JointSetting,
    };
    let mut clamped = [false; 3];
    let imp = loop {
        match impedance_for_settings(scene, scenario, settings) {
            Ok(imp) => break imp,
            Err(ImpedanceDesignError::NegativeSpring { joint, .. })
                if floor == GravityFloor::Clamp && !clamped[joint - 1] =>
            {
                clamped[joint - 1] = true;
                settings[joint - 1] = JointSetting::Explicit {
                    k_nm_per_rad: 0.0,
                    d_nms_per_rad: 0.0,
                };
            }
            Err(e) => return Err(TargetConversionError::Design(e)),
        }
    };
    let mut d_per_damping_ratio = imp.d_nms_per_rad;
    if clamped.contains(&true) {
        // The clamped joints' dampers: damping ratio 1 at the frequency gravity gives them.
        let mut model = pacc_sim::plant::configured_model(scene, scenario)
            .map_err(TargetConversionError::Plant)?;
        pacc_sim::plant::apply_arm_impedance(&mut model, &imp)
            .map_err(TargetConversionError::Plant)?;
        let lin = linearise_arm(&std::sync::Arc::new(model))
            .map_err(TargetConversionError::Linearisation)?;
        for j in (0..3).filter(|j| clamped[*j]) {
            let omega = 2.0 * std::f64::consts::PI * lin.joint_frequency_hz[j];
            d_per_damping_ratio[j] = 2.0 * omega * lin.joint_inertia_kgm2[j];
        }
    }
    Ok(UnitDesign {
        k_nm_per_rad: imp.k_nm_per_rad,
        d_per_damping_ratio,
        clamped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(text: &str) -> Result<ImpedanceGrid, Problem> {
        let spec: ImpedanceSpec =
            toml::from_str(text).map_err(|e| KeyError::new("", e.to_string()))?;
        ImpedanceGrid::from_spec(&spec)
    }

    #[test]
    fn labels_are_short_and_stable() {
        assert_eq!(label_number(2.0), "2");
        assert_eq!(label_number(0.0531829), "0.0532");
        assert_eq!(label_number(0.141421), "0.141");
        assert_eq!(label_number(12.5), "12.5");
        assert_eq!(label_number(1000.0), "1000");
        assert_eq!(label_number(0.0), "0");
        assert_eq!(label_number(9.996), "10");
        assert_eq!(round_significant(0.053182958, 6), 0.0531830);
        assert_eq!(round_significant(123456789.0, 3), 123000000.0);
    }

    #[test]
    fn log_ranges_keep_their_ends_and_round_the_inside() {
        let g = grid(
            "frequency_ratio = { from = 0.5, to = 8, n = 5, scale = \"log\" }\n\
             damping_ratio = { from = 0.02, to = 1, n = 5, scale = \"log\" }\n",
        )
        .unwrap();
        assert_eq!(g.kind, GridKind::FrequencyRatio);
        assert_eq!(g.axes[0], [0.5, 1.0, 2.0, 4.0, 8.0]);
        assert_eq!(g.axes[1], [0.02, 0.053183, 0.141421, 0.376060, 1.0]);
        assert!(g.k2_rule);
        assert_eq!(g.joints, [true, false, true]);
        let p = g.points();
        assert_eq!(p.len(), 25);
        assert_eq!(p[0].label, "fr0.5_z0.02");
        assert_eq!(p[7].label, "fr1_z0.141");
        assert_eq!(p[7].index, [1, 2]);
        assert_eq!(p[7].frequency_hz(0.5), Some(0.5));
        assert_eq!(p[7].damping_ratio(), Some(0.141421));
        let lin =
            grid("k_nm_per_rad = { from = 0, to = 10, n = 3 }\nd_nms_per_rad = [1]\n").unwrap();
        assert_eq!(lin.axes[0], [0.0, 5.0, 10.0]);
    }

    #[test]
    fn fixed_joints_default_to_the_damped_preset_and_the_payload_rule() {
        let g = grid("k_nm_per_rad = [3]\nd_nms_per_rad = [0.2]\n").unwrap();
        let p = &g.points()[0];
        let imp = explicit_impedance(&g.joint_values(p, 5.0, 0.5)).unwrap();
        assert_eq!(imp.k_nm_per_rad, [3.0, 25.0, 3.0]);
        assert_eq!(imp.d_nms_per_rad, [0.2, 1.5, 0.2]);
        let g = grid(
            "joints = [3]\nk_nm_per_rad = [3]\nd_nms_per_rad = [0.2]\nk2_rule = false\n\
             joint2 = { k_nm_per_rad = 8 }\njoint1 = { d_nms_per_rad = 0.5 }\n",
        )
        .unwrap();
        let imp = explicit_impedance(&g.joint_values(&g.points()[0], 2.0, 0.5)).unwrap();
        assert_eq!(imp.k_nm_per_rad, [10.0, 8.0, 3.0]);
        assert_eq!(imp.d_nms_per_rad, [0.5, 1.5, 0.2]);
        let g = grid("joints = [1, 2, 3]\nk_nm_per_rad = [3]\nd_nms_per_rad = [0.2]\n").unwrap();
        assert!(!g.k2_rule);
        let targets = grid("frequency_hz = [1]\ndamping_ratio = [0.1]\n").unwrap();
        let v = targets.joint_values(&targets.points()[0], 1.0, 0.5);
        assert!(explicit_impedance(&v).is_none());
        assert_eq!(
            v[0],
            JointValue::Target {
                frequency_hz: 1.0,
                damping_ratio: 0.1
            }
        );
    }

    #[test]
    fn bad_grids_name_the_key_the_value_and_the_range() {
        let cases: [(&str, &str, &str); 16] = [
            ("k_nm_per_rad = [1]\n", "impedance.d_nms_per_rad", "needs `d_nms_per_rad`"),
            ("damping_ratio = [1]\n", "impedance.frequency_hz", "needs `frequency_hz or frequency_ratio`"),
            ("frequency_ratio = [1]\n", "impedance.damping_ratio", "needs `damping_ratio`"),
            ("joints = []\nk_nm_per_rad = [1]\nd_nms_per_rad = [1]\n", "impedance.joints", "at least one"),
            ("joints = [4]\nk_nm_per_rad = [1]\nd_nms_per_rad = [1]\n", "impedance.joints[0]", "value 4 is out of range, expected 1, 2 or 3"),
            ("joints = [1, 1]\nk_nm_per_rad = [1]\nd_nms_per_rad = [1]\n", "impedance.joints[1]", "twice"),
            ("k_nm_per_rad = [1, 2000]\nd_nms_per_rad = [1]\n", "impedance.k_nm_per_rad[1]", "value 2000 is out of range, expected [0, 1000]"),
            ("k_nm_per_rad = [1, 1]\nd_nms_per_rad = [1]\n", "impedance.k_nm_per_rad[1]", "listed twice"),
            ("k_nm_per_rad = [1, 1.001]\nd_nms_per_rad = [1]\n", "impedance.k_nm_per_rad", "same label \"1\""),
            ("frequency_ratio = { from = 0, to = 8, n = 5 }\ndamping_ratio = [1]\n", "impedance.frequency_ratio.from", "value 0 is out of range, expected (0, 40]"),
            ("frequency_ratio = { from = 1, to = 8, n = 1 }\ndamping_ratio = [1]\n", "impedance.frequency_ratio.n", "value 1 is out of range, expected [2, 100]"),
            ("frequency_ratio = { from = 8, to = 1, n = 3 }\ndamping_ratio = [1]\n", "impedance.frequency_ratio.to", "expected above from = 8"),
            ("frequency_ratio = [1]\ndamping_ratio = { from = 0, to = 1, n = 3, scale = \"log\" }\n", "impedance.damping_ratio.from", "above 0 with scale = \"log\""),
            ("frequency_ratio = [1]\nfrequency_hz = [1]\ndamping_ratio = [1]\n", "impedance.frequency_ratio", "one frequency axis"),
            ("k_nm_per_rad = [1]\nd_nms_per_rad = [1]\ndamping_ratio = [1]\n", "impedance.damping_ratio", "cannot be combined with `k_nm_per_rad`"),
            ("joints = [2]\nk2_rule = true\nk_nm_per_rad = [1]\nd_nms_per_rad = [1]\n", "impedance.k2_rule", "joint 2 is in `joints`"),
        ];
        for (text, key, message) in cases {
            let KeyError { key: k, message: m } = grid(text).unwrap_err();
            assert_eq!(k, key, "{text}: {m}");
            assert!(m.contains(message), "{text}: {m}");
        }
        for (text, key, message) in [
            ("k_nm_per_rad = [1]\nd_nms_per_rad = [1]\nk2_rule = false\n", "impedance.joint2.k_nm_per_rad", "missing"),
            ("k_nm_per_rad = [1]\nd_nms_per_rad = [1]\njoint2 = { k_nm_per_rad = 3 }\n", "impedance.joint2.k_nm_per_rad", "k2_rule = true"),
            ("k_nm_per_rad = [1]\nd_nms_per_rad = [1]\njoint1 = { k_nm_per_rad = 3 }\n", "impedance.joint1", "set by the grid"),
            ("joints = [3]\nk_nm_per_rad = [1]\nd_nms_per_rad = [1]\njoint1 = { d_nms_per_rad = 300 }\n", "impedance.joint1.d_nms_per_rad", "value 300 is out of range, expected [0, 100]"),
            ("", "impedance", "needs two axes"),
        ] {
            let KeyError { key: k, message: m } = grid(text).unwrap_err();
            assert_eq!(k, key, "{text}: {m}");
            assert!(m.contains(message), "{text}: {m}");
        }
        let m = grid("k_nm_per_rad = 5\nd_nms_per_rad = [1]\n")
            .unwrap_err()
            .message;
        assert!(m.contains("a list of numbers or a range"), "{m}");
    }
}
