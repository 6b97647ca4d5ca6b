//! The report of a study with an `[impedance]` grid: maps over the grid per gait and payload with
//! the presets' positions marked, the tuning guide, and the arm's linear model against the
//! simulation (the prediction of each run's RMS and of its amplitudes at the stride harmonics).
//!
//! The maps and the guide use the study's first controller (as the preset figures do).

use super::figures::{
    format_number, GridMapFigure, GridMarker, GridPanel, MarkerShape, ScatterFigure, ScatterPanel,
    ScatterSeries,
};
use crate::study::grid::{label_number, GridKind, GridPoint, ImpedanceGrid};
use crate::study::presets::{preset_scenario, PresetArm, PresetModes, PRESETS, PRESETS_FILE};
use crate::study::spec::{ArmLevel, Condition, Study};
use crate::study::tables::ConditionRuns;
use pacc_metrics::SummaryMetric;
use pacc_sim::scenario::ArmPreset;
use plotters::style::RGBColor;
use std::fmt;
use std::fmt::Write as _;

/// The bound on the arm's motion of the tuning guide: a grid point qualifies when the mean A13
/// of its repetitions is at most this, rad (about the underdamped preset's A13 in the crawls, so
/// that a recommendation never swings the payload as much as UD does).
pub const TUNING_A13_BOUND_RAD: f64 = 0.1;

/// One map of the grid report: file stem, metric, title, colour-bar title, crawls only.
#[derive(Debug, Clone, Copy)]
pub struct GridMapSpec {
    /// File stem.
    pub stem: &'static str,
    /// The metric mapped (the mean over the completed repetitions).
    pub metric: SummaryMetric,
    /// Figure title (the quantity).
    pub title: &'static str,
    /// Colour-bar title (quantity and unit).
    pub value_label: &'static str,
    /// Only the crawls (the trot's line support has no margin).
    pub crawls_only: bool,
}

/// The grid maps, in report order.
pub const GRID_MAPS: [GridMapSpec; 5] = [
    GridMapSpec {
        stem: "grid_a13",
        metric: SummaryMetric::A13Rad,
        title: "A13 = √(RMS q1² + RMS q3²)",
        value_label: "A13 (rad)",
        crawls_only: false,
    },
    GridMapSpec {
        stem: "grid_rms_eq_q1",
        metric: SummaryMetric::RmsEqQ1Rad,
        title: "RMS of q1 (yaw) about the carrying equilibrium",
        value_label: "RMS q1 about equilibrium (rad)",
        crawls_only: false,
    },
    GridMapSpec {
        stem: "grid_rms_eq_q3",
        metric: SummaryMetric::RmsEqQ3Rad,
        title: "RMS of q3 (pitch) about the carrying equilibrium",
        value_label: "RMS q3 about equilibrium (rad)",
        crawls_only: false,
    },
    GridMapSpec {
        stem: "grid_margin_below_0_04",
        metric: SummaryMetric::PctTimeMarginNearBoundary,
        title: "Crawls: time with ZMP margin < 0.04 m",
        value_label: "time with margin < 0.04 m (%)",
        crawls_only: true,
    },
    GridMapSpec {
        stem: "grid_margin_min",
        metric: SummaryMetric::ZmpMarginMinM,
        title: "Crawls: minimum ZMP margin",
        value_label: "minimum margin (m)",
        crawls_only: true,
    },
];

/// File stems of the linear model's figures.
pub const PREDICTION_FIGURES: [&str; 2] = ["grid_prediction", "grid_transmissibility"];

/// Finds the conditions of one controller.
pub struct GridLookup<'a> {
    /// Every condition's runs.
    pub groups: &'a [ConditionRuns<'a>],
    /// The controller.
    pub controller: &'a str,
}

impl<'a> GridLookup<'a> {
    fn find(&self, gait: &str, payload_kg: f64, arm: &str) -> Option<&'a ConditionRuns<'a>> {
        self.groups.iter().find(|g| {
            g.condition.gait == gait
                && g.condition.payload_kg == payload_kg
                && g.condition.arm.label() == arm
                && g.condition.controller == self.controller
        })
    }

    fn mean(&self, gait: &str, payload_kg: f64, arm: &str, metric: SummaryMetric) -> Option<f64> {
        self.find(gait, payload_kg, arm)?
            .stats(metric)
            .map(|s| s.mean)
    }
}

/// Where values fall along one axis of a map, in cell units: the axis's values sorted, cell `i`
/// spanning `[i, i + 1]` around its value; between the cells' values the position is
/// interpolated on a log scale (linear when a value is 0), beyond them extrapolated.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisScale {
    /// The axis's values, ascending.
    pub sorted: Vec<f64>,
    log: bool,
}

impl AxisScale {
    /// The scale of an axis with `values`.
    pub fn new(values: &[f64]) -> AxisScale {
        let mut sorted = values.to_vec();
        sorted.sort_by(f64::total_cmp);
        let log = sorted.iter().all(|v| *v > 0.0);
        AxisScale { sorted, log }
    }

    fn t(&self, v: f64) -> f64 {
        if self.log {
            v.ln()
        } else {
            v
        }
    }

    /// The cell of a value of the axis.
    pub fn index(&self, v: f64) -> Option<usize> {
        self.sorted.iter().position(|x| *x == v)
    }

    /// The position of `v` in cell units, and whether it lies outside the cells.
    pub fn position(&self, v: f64) -> Option<(f64, bool)> {
        let n = self.sorted.len();
        if !v.is_finite() || (self.log && v <= 0.0) || n == 0 {
            return None;
        }
        if n == 1 {
            return Some((0.5, v != self.sorted[0]));
        }
        let tv = self.t(v);
        let ts: Vec<f64> = self.sorted.iter().map(|x| self.t(*x)).collect();
        let i = (0..n - 1)
            .find(|&i| tv <= ts[i + 1])
            .unwrap_or(n - 2)
            .min(n - 2);
        let p = i as f64 + 0.5 + (tv - ts[i]) / (ts[i + 1] - ts[i]);
        Some((p, !(0.0..=n as f64).contains(&p)))
    }
}

/// Where one joint of a preset sits in the grid's coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct PresetPosition {
    /// The preset.
    pub preset: ArmPreset,
    /// The joint, 0-based.
    pub joint: usize,
    /// Its natural frequency (Hz) and damping ratio, held alone at the carrying equilibrium
    /// (target grids), or its spring and damper (stiffness x damping grids).
    pub raw: (f64, f64),
    /// The first and second grid coordinates (the frequency as a ratio of the stride frequency
    /// for ratio grids).
    pub coords: (f64, f64),
}

/// Why the presets' positions at one payload are not known.
#[derive(Debug, Clone, PartialEq)]
pub enum PresetsUnknown {
    /// The study has no run at the payload.
    NoRun {
        /// Payload, kg.
        payload_kg: f64,
    },
    /// The study folder has no usable `presets.csv` (the report says why, once).
    NotRecorded,
    /// `presets.csv` has no row of the preset at the payload.
    NoRow {
        /// The preset.
        preset: ArmPreset,
        /// Payload, kg.
        payload_kg: f64,
    },
    /// The arm with the preset could not be linearised when the folder was set up.
    NotLinearised {
        /// The preset.
        preset: ArmPreset,
        /// Why, as recorded in `presets.csv`.
        reason: String,
    },
}

impl fmt::Display for PresetsUnknown {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PresetsUnknown::NoRun { payload_kg } => {
                write!(f, "the study has no run at {payload_kg} kg")
            }
            PresetsUnknown::NotRecorded => write!(f, "not recorded in `{PRESETS_FILE}`"),
            PresetsUnknown::NoRow { preset, payload_kg } => write!(
                f,
                "`{PRESETS_FILE}` has no row of {} at {payload_kg} kg",
                preset.label()
            ),
            PresetsUnknown::NotLinearised { preset, reason } => {
                write!(f, "{} not linearised: {reason}", preset.label())
            }
        }
    }
}

impl std::error::Error for PresetsUnknown {}

/// Natural frequency (Hz) and damping ratio of each joint of `preset` at `payload_kg`, each held
/// alone at the carrying equilibrium, as recorded in the study folder's `presets.csv`
/// (`recorded`: its rows, `None` when the folder has none).
pub fn preset_frequencies(
    recorded: Option<&[PresetArm]>,
    payload_kg: f64,
    preset: ArmPreset,
) -> Result<[(f64, f64); 3], PresetsUnknown> {
    let arm = recorded
        .ok_or(PresetsUnknown::NotRecorded)?
        .iter()
        .find(|a| a.payload_kg == payload_kg && a.preset == preset)
        .ok_or(PresetsUnknown::NoRow { preset, payload_kg })?;
    match &arm.modes {
        PresetModes::Linearised {
            frequency_hz,
            damping_ratio,
        } => Ok(std::array::from_fn(|j| (frequency_hz[j], damping_ratio[j]))),
        PresetModes::NotLinearised(reason) => Err(PresetsUnknown::NotLinearised {
            preset,
            reason: reason.clone(),
        }),
    }
}

/// The positions of both presets' grid joints for a gait of `stride_frequency_hz` at
/// `payload_kg`, in the grid's coordinates: target grids from the recorded linearisation
/// (`recorded`, [`preset_frequencies`]), stiffness x damping grids from the presets' springs and
/// dampers in the study's scenarios.
pub fn preset_positions(
    study: &Study,
    grid: &ImpedanceGrid,
    recorded: Option<&[PresetArm]>,
    payload_kg: f64,
    stride_frequency_hz: f64,
) -> Result<Vec<PresetPosition>, PresetsUnknown> {
    let mut out = Vec::new();
    for preset in PRESETS {
        let raw: [(f64, f64); 3] = match grid.kind {
            GridKind::Impedance => {
                let imp = preset_scenario(study, payload_kg, preset)
                    .ok_or(PresetsUnknown::NoRun { payload_kg })?
                    .arm_impedance();
                std::array::from_fn(|j| (imp.k_nm_per_rad[j], imp.d_nms_per_rad[j]))
            }
            _ => preset_frequencies(recorded, payload_kg, preset)?,
        };
        for joint in (0..3).filter(|j| grid.joints[*j]) {
            let (a, b) = raw[joint];
            let coords = match grid.kind {
                GridKind::FrequencyRatio => (a / stride_frequency_hz, b),
                _ => (a, b),
            };
            out.push(PresetPosition {
                preset,
                joint,
                raw: (a, b),
                coords,
            });
        }
    }
    Ok(out)
}

fn kg(p: f64) -> String {
    format!("{p} kg")
}

/// The first condition of a gait at a payload under the controller (its stride frequency).
fn condition_of<'a>(
    study: &'a Study,
    gait: &str,
    payload_kg: f64,
    controller: &str,
) -> Option<&'a Condition> {
    study.conditions().iter().find(|c| {
        c.gait == gait
            && c.payload_kg == payload_kg
            && c.controller == controller
            && matches!(c.arm, ArmLevel::Grid(_))
    })
}

const SHAPES: [MarkerShape; 3] = [
    MarkerShape::Circle,
    MarkerShape::Square,
    MarkerShape::Triangle,
];
const JOINT_NAMES: [&str; 3] = ["q1 (yaw)", "q2 (pitch)", "q3 (pitch)"];

fn preset_tag(p: ArmPreset) -> &'static str {
    p.label()
}

/// Per gait and payload (in study order) the presets' positions, or why they are unknown.
pub type PresetMap = Vec<((String, f64), Result<Vec<PresetPosition>, PresetsUnknown>)>;

/// The presets' positions for every gait and payload of the study (`recorded`: the rows of the
/// folder's `presets.csv`, `None` when it has none; see [`preset_positions`]).
pub fn preset_map(
    study: &Study,
    grid: &ImpedanceGrid,
    controller: &str,
    recorded: Option<&[PresetArm]>,
) -> PresetMap {
    let mut by_payload: Vec<(f64, f64, Result<Vec<PresetPosition>, PresetsUnknown>)> = Vec::new();
    let mut out = Vec::new();
    for gait in &study.spec.gaits {
        for &p in &study.spec.payloads_kg {
            let Some(c) = condition_of(study, gait.as_str(), p, controller) else {
                continue;
            };
            let f = c.stride_frequency_hz;
            let cached = by_payload.iter().find(|(q, g, _)| *q == p && *g == f);
            let r = match cached {
                Some((_, _, r)) => r.clone(),
                None => {
                    let r = preset_positions(study, grid, recorded, p, f);
                    by_payload.push((p, f, r.clone()));
                    r
                }
            };
            out.push(((gait.to_string(), p), r));
        }
    }
    out
}

fn positions_for<'m>(
    presets: &'m PresetMap,
    gait: &str,
    payload_kg: f64,
) -> Option<&'m [PresetPosition]> {
    presets
        .iter()
        .find(|((g, p), _)| g == gait && *p == payload_kg)
        .and_then(|(_, r)| r.as_ref().ok())
        .map(Vec::as_slice)
}

/// The grid's axes as map scales (columns: the first axis, rows: the second).
pub fn scales(grid: &ImpedanceGrid) -> [AxisScale; 2] {
    [AxisScale::new(&grid.axes[0]), AxisScale::new(&grid.axes[1])]
}

/// The grid point at cell (column, row) of the map.
fn point_at<'p>(
    points: &'p [GridPoint],
    scales: &[AxisScale; 2],
    col: usize,
    row: usize,
) -> Option<&'p GridPoint> {
    points
        .iter()
        .find(|p| p.values[0] == scales[0].sorted[col] && p.values[1] == scales[1].sorted[row])
}

/// One map figure: a panel per gait (rows) and payload (columns).
pub fn grid_map_figure(
    study: &Study,
    grid: &ImpedanceGrid,
    lookup: &GridLookup<'_>,
    presets: &PresetMap,
    spec: &GridMapSpec,
) -> GridMapFigure {
    let points = grid.points();
    let scales = scales(grid);
    let (nx, ny) = (scales[0].sorted.len(), scales[1].sorted.len());
    let gaits: Vec<&str> = study
        .spec
        .gaits
        .iter()
        .map(|g| g.as_str())
        .filter(|g| !spec.crawls_only || *g != "trot")
        .collect();
    let mut panels = Vec::new();
    for gait in &gaits {
        for &p in &study.spec.payloads_kg {
            let mut cells = vec![vec![None; nx]; ny];
            let mut flagged = vec![vec![false; nx]; ny];
            for (row, (cells_row, flag_row)) in cells.iter_mut().zip(&mut flagged).enumerate() {
                for col in 0..nx {
                    let Some(point) = point_at(&points, &scales, col, row) else {
                        continue;
                    };
                    cells_row[col] = lookup.mean(gait, p, &point.label, spec.metric);
                    flag_row[col] = lookup
                        .find(gait, p, &point.label)
                        .is_some_and(|g| g.condition.clamped_joints.contains(&true));
                }
            }
            let mut markers = Vec::new();
            for pos in positions_for(presets, gait, p).unwrap_or(&[]) {
                let (Some((x, _)), Some((y, _))) = (
                    scales[0].position(pos.coords.0),
                    scales[1].position(pos.coords.1),
                ) else {
                    continue;
                };
                markers.push(GridMarker {
                    x: x.clamp(0.08, nx as f64 - 0.08),
                    y: y.clamp(0.08, ny as f64 - 0.08),
                    shape: SHAPES[pos.joint],
                    filled: pos.preset == ArmPreset::Damped,
                    label: preset_tag(pos.preset).into(),
                });
            }
            panels.push(Some(GridPanel {
                title: format!("{gait}, {}", kg(p)),
                cells,
                flagged,
                markers,
            }));
        }
    }
    // The markers' legend, when the presets' positions are known.
    let marked = panels
        .iter()
        .any(|p| p.as_ref().is_some_and(|p| !p.markers.is_empty()));
    let mut legend = Vec::new();
    for preset in PRESETS.into_iter().filter(|_| marked) {
        for j in (0..3).filter(|j| grid.joints[*j]) {
            legend.push((
                SHAPES[j],
                preset == ArmPreset::Damped,
                format!("{} {}", preset_tag(preset), JOINT_NAMES[j]),
            ));
        }
    }
    let titles = grid.kind.titles();
    let clamped_somewhere = study
        .conditions()
        .iter()
        .any(|c| c.clamped_joints.contains(&true));
    GridMapFigure {
        title: format!("{} ({})", spec.title, lookup.controller),
        x_title: format!("{} (log)", titles[0]),
        y_title: format!("{} (log)", titles[1]),
        x_ticks: scales[0].sorted.iter().map(|v| label_number(*v)).collect(),
        y_ticks: scales[1].sorted.iter().map(|v| label_number(*v)).collect(),
        value_label: spec.value_label.into(),
        columns: study.spec.payloads_kg.len(),
        panels,
        legend,
        flag_note: clamped_somewhere
            .then(|| "*: a joint without spring (target below its gravity floor)".to_string()),
    }
}

/// What the tuning guide ranks a gait by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Criterion {
    /// Smallest mean % time with ZMP margin < 0.04 m among the points with mean A13 at most
    /// [`TUNING_A13_BOUND_RAD`] (ties: the larger minimum margin): the crawls.
    Margin,
    /// Smallest mean A13 (a gait without a margin: the trot's line support).
    A13,
}

impl Criterion {
    fn metric(self) -> SummaryMetric {
        match self {
            Criterion::Margin => SummaryMetric::PctTimeMarginNearBoundary,
            Criterion::A13 => SummaryMetric::A13Rad,
        }
    }
}

/// How a preset compares with the recommended grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct PresetComparison {
    /// The preset.
    pub preset: ArmPreset,
    /// Its value of the criterion's metric.
    pub value: Option<f64>,
    /// Its mean A13, rad.
    pub a13_rad: Option<f64>,
    /// `value` minus the recommended point's value.
    pub delta: Option<f64>,
    /// `None`: from the preset's own runs; else the label of the grid point nearest the preset
    /// (the study has no runs of it).
    pub nearest_point: Option<String>,
}

/// The recommended grid point of one gait and payload.
#[derive(Debug, Clone, PartialEq)]
pub struct TuningRow {
    /// Gait.
    pub gait: String,
    /// Payload, kg.
    pub payload_kg: f64,
    /// What it is ranked by.
    pub criterion: Criterion,
    /// The recommended point (none when no point has data, or none is within the A13 bound).
    pub best: Option<GridPoint>,
    /// The condition of the recommended point (its springs and dampers).
    pub best_condition: Option<Condition>,
    /// Its mean % time with margin < 0.04 m, mean minimum margin (m) and mean A13 (rad).
    pub best_values: (Option<f64>, Option<f64>, Option<f64>),
    /// Points with data, and of those within the A13 bound.
    pub counts: (usize, usize),
    /// D and UD against it.
    pub presets: Vec<PresetComparison>,
}

/// The grid point nearest a preset's joints (in map cells, summed over the grid's joints).
fn nearest_point<'p>(
    points: &'p [GridPoint],
    scales: &[AxisScale; 2],
    positions: &[PresetPosition],
    preset: ArmPreset,
) -> Option<&'p GridPoint> {
    let targets: Vec<(f64, f64)> = positions
        .iter()
        .filter(|p| p.preset == preset)
        .filter_map(|p| {
            Some((
                scales[0].position(p.coords.0)?.0,
                scales[1].position(p.coords.1)?.0,
            ))
        })
        .collect();
    if targets.is_empty() {
        return None;
    }
    points.iter().min_by(|a, b| {
        let d = |p: &GridPoint| {
            let (cx, cy) = (
                scales[0].index(p.values[0]).unwrap_or(0) as f64 + 0.5,
                scales[1].index(p.values[1]).unwrap_or(0) as f64 + 0.5,
            );
            targets
                .iter()
                .map(|(x, y)| (x - cx).powi(2) + (y - cy).powi(2))
                .sum::<f64>()
        };
        d(a).total_cmp(&d(b))
    })
}

/// The tuning guide: for every gait and payload, the grid point that keeps the ZMP furthest
/// from the support polygon's edges with bounded arm motion, and the presets against it.
pub fn tuning_guide(
    study: &Study,
    grid: &ImpedanceGrid,
    lookup: &GridLookup<'_>,
    presets: &PresetMap,
) -> Vec<TuningRow> {
    let points = grid.points();
    let scales = scales(grid);
    let study_presets = study.spec.arm_presets();
    let mut rows = Vec::new();
    for gait in &study.spec.gaits {
        for &p in &study.spec.payloads_kg {
            let value = |label: &str, m: SummaryMetric| lookup.mean(gait.as_str(), p, label, m);
            let with_data: Vec<&GridPoint> = points
                .iter()
                .filter(|g| value(&g.label, SummaryMetric::A13Rad).is_some())
                .collect();
            let has_margin = with_data
                .iter()
                .any(|g| value(&g.label, SummaryMetric::PctTimeMarginNearBoundary).is_some());
            // The trot's line support is left out of the margin statistics (its few samples
            // on three or four feet are the transitions): it is ranked by A13.
            let criterion = if has_margin && gait != "trot" {
                Criterion::Margin
            } else {
                Criterion::A13
            };
            let within: Vec<&GridPoint> = with_data
                .iter()
                .copied()
                .filter(|g| {
                    value(&g.label, SummaryMetric::A13Rad)
                        .is_some_and(|a| a <= TUNING_A13_BOUND_RAD)
                })
                .collect();
            let best = match criterion {
                Criterion::Margin => within
                    .iter()
                    .filter_map(|g| {
                        Some((
                            *g,
                            value(&g.label, SummaryMetric::PctTimeMarginNearBoundary)?,
                            value(&g.label, SummaryMetric::ZmpMarginMinM).unwrap_or(f64::NAN),
                        ))
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1).then(b.2.total_cmp(&a.2)))
                    .map(|x| x.0),
                Criterion::A13 => with_data
                    .iter()
                    .filter_map(|g| Some((*g, value(&g.label, SummaryMetric::A13Rad)?)))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|x| x.0),
            };
            let metric = criterion.metric();
            let best_value = best.and_then(|g| value(&g.label, metric));
            let positions = positions_for(presets, gait.as_str(), p).unwrap_or(&[]);
            let comparisons = PRESETS
                .into_iter()
                .map(|preset| {
                    let (label, nearest) = if study_presets.contains(&preset) {
                        (Some(preset.label().to_string()), None)
                    } else {
                        let n = nearest_point(&points, &scales, positions, preset)
                            .map(|g| g.label.clone());
                        (n.clone(), n)
                    };
                    let v = label.as_deref().and_then(|l| value(l, metric));
                    PresetComparison {
                        preset,
                        value: v,
                        a13_rad: label
                            .as_deref()
                            .and_then(|l| value(l, SummaryMetric::A13Rad)),
                        delta: v.zip(best_value).map(|(a, b)| a - b),
                        nearest_point: nearest,
                    }
                })
                .collect();
            rows.push(TuningRow {
                gait: gait.to_string(),
                payload_kg: p,
                criterion,
                best: best.cloned(),
                best_condition: best
                    .and_then(|g| lookup.find(gait.as_str(), p, &g.label))
                    .map(|g| g.condition.clone()),
                best_values: best.map_or((None, None, None), |g| {
                    (
                        value(&g.label, SummaryMetric::PctTimeMarginNearBoundary),
                        value(&g.label, SummaryMetric::ZmpMarginMinM),
                        value(&g.label, SummaryMetric::A13Rad),
                    )
                }),
                counts: (with_data.len(), within.len()),
                presets: comparisons,
            });
        }
    }
    rows
}

/// Pearson's correlation of paired values; `None` with fewer than 3 pairs or no spread.
pub fn correlation(pairs: &[(f64, f64)]) -> Option<f64> {
    let n = pairs.len() as f64;
    if pairs.len() < 3 {
        return None;
    }
    let (mx, my) = (
        pairs.iter().map(|p| p.0).sum::<f64>() / n,
        pairs.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for (x, y) in pairs {
        sxy += (x - mx) * (y - my);
        sxx += (x - mx).powi(2);
        syy += (y - my).powi(2);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// The median of `values` (`None` when empty).
pub fn median(mut values: Vec<f64>) -> Option<f64> {
    values.retain(|v| v.is_finite());
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    })
}

/// The linear model against the simulation for one joint: (simulated, predicted) RMS per run,
/// and per stride harmonic the (simulated, predicted) amplitudes with the harmonic's frequency
/// over the joint's natural frequency.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct JointPrediction {
    /// (simulated, predicted) RMS about the mean, rad, one pair a completed grid run, by gait.
    pub rms: Vec<(String, f64, f64)>,
    /// (harmonic index from 1, frequency / natural frequency, simulated, predicted amplitude,
    /// the run's value of the grid's second axis: its damping ratio or damper).
    pub harmonics: Vec<(usize, f64, f64, f64, f64)>,
}

/// The linear model's predictions of the study's completed grid runs (those whose summary
/// has them), for joints 1 and 3.
pub fn predictions(groups: &[ConditionRuns<'_>], controller: &str) -> [JointPrediction; 2] {
    let mut out = [JointPrediction::default(), JointPrediction::default()];
    for g in groups {
        let ArmLevel::Grid(point) = &g.condition.arm else {
            continue;
        };
        if g.condition.controller != controller {
            continue;
        }
        for s in &g.completed {
            let Some(arm) = s.excitation.as_ref().and_then(|e| e.arm.as_ref()) else {
                continue;
            };
            for (slot, j) in [(0, 0), (1, 2)] {
                out[slot].rms.push((
                    g.condition.gait.to_string(),
                    arm.rms_q_measured_rad[j],
                    arm.rms_q_predicted_rad[j],
                ));
                let fn_hz = arm.joint_frequency_hz[j];
                if fn_hz > 0.0 {
                    for (k, f) in arm.harmonics_hz.iter().enumerate() {
                        let (Some(m), Some(p)) = (
                            arm.q_amplitude_measured_rad[j].get(k),
                            arm.q_amplitude_predicted_rad[j].get(k),
                        ) else {
                            continue;
                        };
                        out[slot]
                            .harmonics
                            .push((k + 1, f / fn_hz, *m, *p, point.values[1]));
                    }
                }
            }
        }
    }
    out
}

/// Where the stride harmonics fall on the presets' arm modes, for the transmissibility
/// figure's panels (joints 1 and 3): one mark `(k f_stride / f_n, "UD 2 kg cc k=2")` for each
/// preset, payload, gait and harmonic whose ratio lies within a factor sqrt(2) of resonance
/// (where a lightly damped joint amplifies its excitation: its transmissibility exceeds 1 below
/// sqrt(2)), from the first completed run's own linearisation. Marks of gaits with the same
/// stride frequency share one label.
pub fn preset_harmonic_marks(
    groups: &[ConditionRuns<'_>],
    controller: &str,
) -> [Vec<(f64, String)>; 2] {
    let mut out: [Vec<(f64, String)>; 2] = [Vec::new(), Vec::new()];
    for (slot, j) in [(0, 0), (1, 2)] {
        // (preset, payload, harmonic, ratio) -> gaits
        let mut marks: Vec<(String, f64, usize, f64, Vec<String>)> = Vec::new();
        for g in groups {
            let ArmLevel::Preset(preset) = &g.condition.arm else {
                continue;
            };
            if g.condition.controller != controller {
                continue;
            }
            let Some(arm) = g
                .completed
                .iter()
                .find_map(|s| s.excitation.as_ref().and_then(|e| e.arm.as_ref()))
            else {
                continue;
            };
            let fn_hz = arm.joint_frequency_hz[j];
            if fn_hz <= 0.0 {
                continue;
            }
            for (k, f) in arm.harmonics_hz.iter().enumerate() {
                let ratio = f / fn_hz;
                if !(std::f64::consts::FRAC_1_SQRT_2..=std::f64::consts::SQRT_2).contains(&ratio) {
                    continue;
                }
                let key = (preset.label().to_string(), g.condition.payload_kg, k + 1);
                let gait = g.condition.gait.to_string();
                match marks.iter_mut().find(|m| {
                    (m.0.as_str(), m.1, m.2) == (key.0.as_str(), key.1, key.2)
                        && (m.3 - ratio).abs() < 1e-3 * ratio
                }) {
                    Some(m) => m.4.push(gait),
                    None => marks.push((key.0, key.1, key.2, ratio, vec![gait])),
                }
            }
        }
        out[slot] = marks
            .into_iter()
            .map(|(preset, payload, k, ratio, gaits)| {
                let gaits = if gaits.len() > 2 {
                    "crawls".to_string()
                } else {
                    gaits.join("/")
                };
                (ratio, format!("{preset} {payload} kg {gaits} k={k}"))
            })
            .collect();
    }
    out
}

/// Colours of the gaits in the prediction figure.
const GAIT_COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// The runs whose predicted RMS is off the simulated one by more than a factor of 2.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionOutliers {
    /// Runs compared.
    pub runs: usize,
    /// Runs predicted above twice the simulated RMS.
    pub over: usize,
    /// Runs predicted below half the simulated RMS.
    pub under: usize,
    /// The largest predicted / simulated ratio, with its gait and predicted RMS (rad).
    pub worst: Option<(f64, String, f64)>,
}

impl PredictionOutliers {
    /// The figure panel's line: counts and the largest ratio.
    pub fn short_text(&self) -> String {
        let worst = self.worst.as_ref().map_or(String::new(), |(r, g, _)| {
            format!(", largest {} ({g})", format_number(*r, 1))
        });
        format!(
            "{} of {} > 2x, {} < 0.5x{worst}",
            self.over, self.runs, self.under
        )
    }

    /// The report's line: counts, the largest ratio and its predicted RMS.
    pub fn text(&self) -> String {
        let worst = self.worst.as_ref().map_or(String::new(), |(r, g, p)| {
            format!(
                ", largest {} ({g}, predicted {} rad)",
                format_number(*r, 1),
                format_number(*p, 3)
            )
        });
        format!(
            "{} of {} runs > 2x, {} < 0.5x{worst}",
            self.over, self.runs, self.under
        )
    }
}

/// Counts the (gait, simulated, predicted) RMS pairs off by more than a factor of 2.
pub fn prediction_outliers(rms: &[(String, f64, f64)]) -> PredictionOutliers {
    let valid = rms.iter().filter(|(_, m, p)| *m > 0.0 && p.is_finite());
    let mut out = PredictionOutliers {
        runs: 0,
        over: 0,
        under: 0,
        worst: None,
    };
    for (gait, m, p) in valid {
        let ratio = p / m;
        out.runs += 1;
        out.over += usize::from(ratio > 2.0);
        out.under += usize::from(ratio < 0.5);
        if out.worst.as_ref().is_none_or(|(r, _, _)| ratio > *r) {
            out.worst = Some((ratio, gait.clone(), *p));
        }
    }
    out
}

/// Predicted against simulated RMS of q1 and q3, one point a run, coloured by gait.
pub fn prediction_figure(study: &Study, pred: &[JointPrediction; 2]) -> ScatterFigure {
    let panels = pred
        .iter()
        .zip(["q1 (yaw)", "q3 (pitch)"])
        .map(|(jp, name)| {
            let pairs: Vec<(f64, f64)> = jp.rms.iter().map(|(_, m, p)| (*m, *p)).collect();
            let r = correlation(&pairs);
            let ratio = median(pairs.iter().map(|(m, p)| p / m).collect());
            let outliers = prediction_outliers(&jp.rms);
            ScatterPanel {
                title: format!("RMS of {name}"),
                series: study
                    .spec
                    .gaits
                    .iter()
                    .enumerate()
                    .map(|(i, gait)| ScatterSeries {
                        label: gait.to_string(),
                        color: GAIT_COLORS[i % GAIT_COLORS.len()],
                        filled: true,
                        points: jp
                            .rms
                            .iter()
                            .filter(|(g, _, _)| g == gait.as_str())
                            .map(|(_, m, p)| (*m, *p))
                            .collect(),
                    })
                    .collect(),
                identity_line: true,
                x_references: Vec::new(),
                note: format!(
                    "r = {}, median predicted / simulated = {}\n{}",
                    r.map_or("n/a".into(), |r| format_number(r, 3)),
                    ratio.map_or("n/a".into(), |r| format_number(r, 3)),
                    outliers.short_text()
                ),
            }
        })
        .collect();
    ScatterFigure {
        title: "Linear model vs simulation: RMS of the arm joints over the grid's runs".into(),
        x_label: "simulated RMS about the mean (rad)".into(),
        y_label: "predicted RMS (rad)".into(),
        panels,
        equal_axes: true,
        key: "line: prediction = simulation".into(),
    }
}

/// The presets' harmonic marks numbered from 1 in increasing ratio: (number, ratio, label).
pub fn numbered_marks(marks: &[(f64, String)]) -> Vec<(usize, f64, String)> {
    let mut sorted = marks.to_vec();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    sorted
        .into_iter()
        .enumerate()
        .map(|(i, (x, label))| (i + 1, x, label))
        .collect()
}

/// Colours of the levels of the grid's second axis in the harmonics figure, lowest first.
const LEVEL_COLORS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(31, 119, 180),
    RGBColor(148, 103, 189),
    RGBColor(90, 90, 90),
];

/// Amplitudes at the stride harmonics against the harmonic's frequency over the joint's
/// natural frequency, every grid run: simulated (filled) and predicted (hollow), coloured by the
/// grid's second axis (damping ratio, or damper). Vertical marks: resonance, and where the
/// presets' stride harmonics fall on their own modes (`marks`, [`preset_harmonic_marks`]).
pub fn transmissibility_figure(
    grid: &ImpedanceGrid,
    pred: &[JointPrediction; 2],
    marks: &[Vec<(f64, String)>; 2],
) -> ScatterFigure {
    let mut levels = grid.axes[1].clone();
    levels.sort_by(f64::total_cmp);
    let name = match grid.kind {
        GridKind::Impedance => "d",
        _ => "ζ",
    };
    let panels = pred
        .iter()
        .zip(marks)
        .zip(["q1 (yaw)", "q3 (pitch)"])
        .map(|((jp, preset_marks), joint)| {
            let mut series = Vec::new();
            for (i, level) in levels.iter().enumerate() {
                let color = LEVEL_COLORS[i % LEVEL_COLORS.len()];
                let at = || jp.harmonics.iter().filter(move |h| h.4 == *level);
                let label = format!("{name} = {}", label_number(*level));
                series.push(ScatterSeries {
                    label: label.clone(),
                    color,
                    filled: true,
                    points: at().map(|h| (h.1, h.2)).collect(),
                });
                series.push(ScatterSeries {
                    label,
                    color,
                    filled: false,
                    points: at().map(|h| (h.1, h.3)).collect(),
                });
            }
            // The presets' marks carry their number ([`numbered_marks`]); the report lists them.
            ScatterPanel {
                title: format!("{joint} at the stride harmonics"),
                series,
                identity_line: false,
                x_references: std::iter::once((1.0, "resonance".to_string()))
                    .chain(
                        numbered_marks(preset_marks)
                            .into_iter()
                            .map(|(n, x, _)| (x, n.to_string())),
                    )
                    .collect(),
                note: String::new(),
            }
        })
        .collect();
    ScatterFigure {
        title: "Arm amplitude at the stride harmonics k = 1..5: simulation vs linear model".into(),
        x_label: "k f_stride / f_n of the joint".into(),
        y_label: "amplitude at the harmonic (rad)".into(),
        panels,
        equal_axes: false,
        key: "filled: simulation, hollow: model; numbered lines: report.md".into(),
    }
}

fn opt(v: Option<f64>, decimals: usize) -> String {
    v.map_or("n/a".into(), |x| format_number(x, decimals))
}

fn signed_opt(v: Option<f64>, decimals: usize) -> String {
    match v {
        None => "n/a".into(),
        Some(x) => {
            let t = format_number(x, decimals);
            if x > 0.0 && t != format_number(0.0, decimals) {
                format!("+{t}")
            } else {
                t
            }
        }
    }
}

/// The grid part of `report.md`: the maps, where the presets sit, the tuning guide and the
/// linear model's checks (`predictions_drawn`: whether its figures were drawn;
/// `presets_missing`: why the folder's `presets.csv` could not be used, when it could not).
#[allow(clippy::too_many_arguments)]
pub fn markdown(
    study: &Study,
    grid: &ImpedanceGrid,
    controller: &str,
    presets: &PresetMap,
    presets_missing: Option<&str>,
    guide: &[TuningRow],
    pred: &[JointPrediction; 2],
    marks: &[Vec<(f64, String)>; 2],
    predictions_drawn: bool,
) -> String {
    let mut md = String::new();
    let keys = grid.kind.keys();
    let joints: Vec<String> = (0..3)
        .filter(|j| grid.joints[*j])
        .map(|j| (j + 1).to_string())
        .collect();
    let _ = writeln!(
        md,
        "## Impedance grid\n\n{} x {} points over joint(s) {} (`{}` x `{}`: {} x {}), applied \
         alike to each; the other joints keep {}. Maps and guide for controller `{controller}`; \
         each cell is the mean over the completed repetitions. Markers: where the presets' \
         joints sit in these coordinates (black: D, white: UD; circle q1, square q2, triangle \
         q3; drawn at the edge when outside the grid).\n",
        grid.axes[0].len(),
        grid.axes[1].len(),
        joints.join(", "),
        keys[0],
        keys[1],
        grid.axes[0]
            .iter()
            .map(|v| label_number(*v))
            .collect::<Vec<_>>()
            .join(", "),
        grid.axes[1]
            .iter()
            .map(|v| label_number(*v))
            .collect::<Vec<_>>()
            .join(", "),
        if grid.k2_rule {
            "the damped preset's values, k2 the payload rule"
        } else {
            "their given values"
        }
    );
    if study
        .conditions()
        .iter()
        .any(|c| c.clamped_joints.contains(&true))
    {
        let _ = writeln!(
            md,
            "A `*` after a value: in that cell a joint's target frequency is below what gravity \
             alone gives it, and it has no spring (`gravity_floor = \"clamp\"`; its damper is set \
             for the target damping ratio at the frequency it has).\n"
        );
    }
    for spec in GRID_MAPS {
        let _ = writeln!(
            md,
            "### {}\n\n![{}]({}.png)\n\n[SVG]({}.svg)\n",
            spec.title, spec.stem, spec.stem, spec.stem
        );
    }
    // Where the presets sit.
    let _ = writeln!(md, "### Where the presets sit\n");
    if grid.kind == GridKind::Impedance {
        let _ = writeln!(
            md,
            "D: k = 10 N m/rad, d = 1 N m s/rad on joints 1 and 3; UD: k1 = 0.5, k3 = 0.1 N m/rad, \
             d = 0.05 N m s/rad.\n"
        );
    } else if let Some(why) = presets_missing {
        let _ = writeln!(
            md,
            "Not known: {why}. The maps are drawn without the presets' markers, and the tuning \
             guide compares a preset the study does not run with no grid point.\n"
        );
    } else {
        let _ = writeln!(
            md,
            "Each joint held alone at the carrying equilibrium (gravity included), as recorded in \
             the study folder's `{PRESETS_FILE}`: natural frequency, damping ratio and, for the \
             map, the grid coordinate.\n"
        );
        let _ = writeln!(
            md,
            "| gait | payload | preset | joint | f_n (Hz) | damping ratio | {} | inside the grid |\n\
             |---|---|---|---|---|---|---|---|",
            if grid.kind == GridKind::FrequencyRatio {
                "f_n / stride frequency"
            } else {
                "f_n (Hz)"
            }
        );
        let sc = scales(grid);
        for ((gait, p), r) in presets {
            match r {
                Err(why) => {
                    let _ = writeln!(md, "| {gait} | {} | n/a: {why} | | | | | |", kg(*p));
                }
                Ok(positions) => {
                    for pos in positions {
                        let inside = matches!(
                            (sc[0].position(pos.coords.0), sc[1].position(pos.coords.1)),
                            (Some((_, false)), Some((_, false)))
                        );
                        let _ = writeln!(
                            md,
                            "| {gait} | {} | {} | {} | {} | {} | {} | {} |",
                            kg(*p),
                            pos.preset.label(),
                            JOINT_NAMES[pos.joint],
                            format_number(pos.raw.0, 3),
                            format_number(pos.raw.1, 4),
                            format_number(pos.coords.0, 3),
                            if inside { "yes" } else { "no" }
                        );
                    }
                }
            }
        }
        md.push('\n');
    }
    // Tuning guide.
    let _ = writeln!(
        md,
        "### Tuning guide\n\nFor each gait and payload, the grid point that keeps the ZMP \
         furthest from the support polygon's edges: the smallest mean % of the time with the \
         margin below 0.04 m among the points whose mean A13 is at most {} rad (ties: the larger \
         mean minimum margin). The trot has no margin (line support): its row gives the point with \
         the smallest A13. D and UD: their value of the same metric and its difference to the \
         recommended point (Delta = preset - point; positive: the preset spends more time near an \
         edge, or swings more), from their own runs when the study has them, else from the grid \
         point nearest to them (named, in italics).\n",
        format_number(TUNING_A13_BOUND_RAD, 2)
    );
    let _ = writeln!(
        md,
        "| gait | payload | ranked by | point | k1, k2, k3 (N m/rad) | d1, d2, d3 (N m s/rad) | \
         % < 0.04 m | min margin (m) | A13 (rad) | points within bound | D (Delta) | UD (Delta) |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for row in guide {
        let (metric_name, decimals) = match row.criterion {
            Criterion::Margin => ("% < 0.04 m", 2),
            Criterion::A13 => ("A13", 4),
        };
        let (point, k, d) = match (&row.best, &row.best_condition) {
            (Some(g), Some(c)) => (
                format!("`{}`", g.label),
                c.k_nm_per_rad
                    .iter()
                    .map(|v| label_number(*v))
                    .collect::<Vec<_>>()
                    .join(", "),
                c.d_nms_per_rad
                    .iter()
                    .map(|v| label_number(*v))
                    .collect::<Vec<_>>()
                    .join(", "),
            ),
            _ => (
                if row.counts.0 == 0 {
                    "n/a (no completed run)".into()
                } else {
                    "none within the bound".into()
                },
                String::new(),
                String::new(),
            ),
        };
        let _ = write!(
            md,
            "| {} | {} | {metric_name} | {point} | {k} | {d} | {} | {} | {} | {} of {} |",
            row.gait,
            kg(row.payload_kg),
            opt(row.best_values.0, 2),
            opt(row.best_values.1, 4),
            opt(row.best_values.2, 4),
            row.counts.1,
            row.counts.0
        );
        for c in &row.presets {
            let source = c
                .nearest_point
                .as_ref()
                .map_or(String::new(), |l| format!(" *at `{l}`*"));
            let _ = write!(
                md,
                " {} ({}){source} |",
                opt(c.value, decimals),
                signed_opt(c.delta, decimals)
            );
        }
        md.push('\n');
    }
    md.push('\n');
    // The linear model.
    let _ = writeln!(md, "### The arm's linear model against the simulation\n");
    if !predictions_drawn {
        let _ = writeln!(
            md,
            "Not drawn: no completed grid run's summary has the linear model's prediction \
             (`excitation.arm`: runs too short for spectra, or summaries of an older version).\n"
        );
        return md;
    }
    let _ = writeln!(
        md,
        "Each completed grid run's RMS of q1 and q3 and its amplitudes at the stride harmonics, \
         predicted by the arm's linear model (linearised at the run's carrying equilibrium, driven \
         by the run's measured trunk motion), against the simulation (the same samples).\n\n\
         ![{0}]({0}.png)\n\n[SVG]({0}.svg)\n\n![{1}]({1}.png)\n\n[SVG]({1}.svg)\n",
        PREDICTION_FIGURES[0], PREDICTION_FIGURES[1]
    );
    for (joint_marks, joint) in marks.iter().zip(["q1", "q3"]) {
        let list: Vec<String> = numbered_marks(joint_marks)
            .into_iter()
            .map(|(n, x, label)| format!("{n}: {label} ({})", format_number(x, 2)))
            .collect();
        if !list.is_empty() {
            let _ = writeln!(
                md,
                "Numbered lines of the {joint} panel (harmonic / natural frequency): {}.\n",
                list.join("; ")
            );
        }
    }
    for (jp, joint) in pred.iter().zip(["q1", "q3"]) {
        let _ = writeln!(
            md,
            "Predicted / simulated RMS of {joint}: {}.\n",
            prediction_outliers(&jp.rms).text()
        );
    }
    let _ = writeln!(
        md,
        "| joint | runs | r (RMS) | r (log10 RMS) | median predicted / simulated RMS | median ratio \
         at k = 1, 2, 3, 4, 5 |\n|---|---|---|---|---|---|"
    );
    for (jp, name) in pred.iter().zip(["q1 (yaw)", "q3 (pitch)"]) {
        let pairs: Vec<(f64, f64)> = jp.rms.iter().map(|(_, m, p)| (*m, *p)).collect();
        let logs: Vec<(f64, f64)> = pairs
            .iter()
            .filter(|(m, p)| *m > 0.0 && *p > 0.0)
            .map(|(m, p)| (m.log10(), p.log10()))
            .collect();
        let ratio = median(pairs.iter().map(|(m, p)| p / m).collect());
        let per_k: Vec<String> = (1..=5)
            .map(|k| {
                opt(
                    median(
                        jp.harmonics
                            .iter()
                            .filter(|h| h.0 == k && h.2 > 0.0)
                            .map(|h| h.3 / h.2)
                            .collect(),
                    ),
                    3,
                )
            })
            .collect();
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {} | {} | {} |",
            pairs.len(),
            opt(correlation(&pairs), 3),
            opt(correlation(&logs), 3),
            opt(ratio, 3),
            per_k.join(", ")
        );
    }
    md.push('\n');
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_positions_interpolate_on_a_log_scale() {
        let s = AxisScale::new(&[4.0, 1.0, 2.0]);
        assert_eq!(s.sorted, [1.0, 2.0, 4.0]);
        assert_eq!(s.position(2.0), Some((1.5, false)));
        let (p, out) = s.position(2.0f64.sqrt()).unwrap();
        assert!((p - 1.0).abs() < 1e-12 && !out);
        let (p, out) = s.position(16.0).unwrap();
        assert!((p - 4.5).abs() < 1e-12 && out);
        assert_eq!(s.position(0.0), None);
        let lin = AxisScale::new(&[0.0, 10.0]);
        assert_eq!(lin.position(5.0), Some((1.0, false)));
        assert_eq!(AxisScale::new(&[3.0]).position(3.0), Some((0.5, false)));
    }

    #[test]
    fn correlation_and_median() {
        assert!((correlation(&[(1.0, 2.0), (2.0, 4.0), (3.0, 6.0)]).unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(correlation(&[(1.0, 2.0), (2.0, 4.0)]), None);
        assert_eq!(median(vec![3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(vec![4.0, 1.0, 2.0, 3.0]), Some(2.5));
        assert_eq!(median(Vec::new()), None);
    }

    #[test]
    fn outliers_are_counted_both_ways_and_the_worst_named() {
        let rms = vec![
            ("cc".to_string(), 0.1, 0.11),
            ("cdc".to_string(), 0.05, 5.0),
            ("trot".to_string(), 0.02, 0.005),
            ("bdc".to_string(), 0.0, 1.0),
        ];
        let o = prediction_outliers(&rms);
        assert_eq!((o.runs, o.over, o.under), (3, 1, 1));
        assert_eq!(o.worst, Some((100.0, "cdc".to_string(), 5.0)));
        assert_eq!(
            o.text(),
            "1 of 3 runs > 2x, 1 < 0.5x, largest 100.0 (cdc, predicted 5.000 rad)"
        );
    }

    #[test]
    fn marks_are_numbered_in_increasing_ratio() {
        let marks = vec![(1.2, "b".to_string()), (0.8, "a".to_string())];
        assert_eq!(
            numbered_marks(&marks),
            vec![(1, 0.8, "a".to_string()), (2, 1.2, "b".to_string())]
        );
    }
}
