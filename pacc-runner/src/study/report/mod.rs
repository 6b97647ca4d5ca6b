//! `report DIR`: the study's figures (SVG and PNG) and `report.md`, from a study folder.
//!
//! The statistics come from the runs' `summary.json` files only, over the runs whose outcome is
//! `completed`; every other run is listed in `report.md` and its bar or cell shows `n/a` when
//! no repetition of the condition completed. The time-series figure reads two MCAP logs.
//!
//! Figures (each `<stem>.svg` + `<stem>.png` in `DIR/report/`):
//! - `crawl_margin`: crawls' % time with ZMP margin < 0.04 m, D vs UD, per gait and payload;
//! - `arm_rms_<p>kg`: RMS of q1, q2, q3 at 2 kg (`arm_rms_2kg`; the payload nearest 2 kg, named
//!   in the file, if the study has no 2 kg), every gait, D vs UD;
//! - `design_map`: Delta = UD - D of % time < 0.04 m (crawls), % time < 0 (crawls), A13 (all);
//! - `time_series`: arm joints and ZMP margin of repetition 0 of the circular crawl at 5 kg,
//!   D vs UD (the first gait / the largest payload when the study lacks `cc` / 5 kg), and
//!   `time_series_zoom`: the same, three strides from the end of the transient at full rate.
//!
//! These four need the presets: a study without any (an `[impedance]` grid alone) leaves them
//! out. A study with an `[impedance]` grid adds ([`grid`](mod@grid)):
//! - `grid_a13`, `grid_rms_eq_q1`, `grid_rms_eq_q3`, `grid_margin_below_0_04`,
//!   `grid_margin_min`: maps over the grid, a panel per gait and payload, the presets marked;
//! - `grid_prediction`, `grid_transmissibility`: the arm's linear model against the simulation,
//!   when the runs' summaries have its prediction;
//! - in `report.md`, where the presets sit and the tuning guide.

mod envelope;
mod events;
mod figures;
mod font;
pub mod grid;
mod pressure;
pub mod robustness;
mod settling;
mod svg_text;
mod timeseries;

pub use figures::{
    draw_heat_map, format_delta, format_log_tick, format_number, render, Bar, BarFigure, BarGroup,
    BarPanel, DrawError, DrawResult, Figure, GridMapFigure, GridMarker, GridPanel, HeatMap,
    HeatMapFigure, Line, MarkerShape, ScatterFigure, ScatterPanel, ScatterSeries, SeriesStyle,
    TimePanel, TimeSeriesFigure,
};
pub(crate) use font::ensure_font;
pub use font::{font_path, FontError, FONT_ENV};
pub use robustness::{robustness_table, RobustnessRow};
pub use timeseries::{read_time_series, RunTimeSeries};

use super::error::StudyError;
use super::folder::{write_atomic, RunState, StudyFolder};
use super::spec::Study;
use super::tables::{group_by_condition, state_detail, state_label, ConditionRuns};
use pacc_metrics::{DesignDelta, RepetitionStats, SummaryMetric};
use pacc_sim::scenario::ArmPreset;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The figure stems, in report order.
pub const FIGURES: [&str; 4] = ["crawl_margin", "arm_rms", "design_map", "time_series"];

/// The file stem of the arm RMS figure: named after the payload it shows (`arm_rms_2kg`, or
/// `arm_rms_5kg` in a study without 2 kg), never after one it does not.
pub fn arm_rms_stem(study: &Study) -> String {
    format!("{}_{}kg", FIGURES[1], rms_payload(study))
}

/// Largest number of points drawn per line of the time-series figure.
const MAX_POINTS_PER_LINE: usize = 3000;

/// What `report` wrote.
#[derive(Debug, Clone)]
pub struct ReportOutput {
    /// `DIR/report`.
    pub dir: PathBuf,
    /// Every file written.
    pub files: Vec<PathBuf>,
    /// Runs of the matrix that did not complete, with their state.
    pub not_completed: Vec<(String, String)>,
    /// Why the time-series figure is absent, when it is.
    pub time_series_missing: Option<String>,
    /// Why the presets are not marked on a target grid's maps, when they are not: the study
    /// folder's `presets.csv` is missing (a folder set up by an older version) or unusable.
    pub presets_missing: Option<String>,
    /// Runs whose `summary.json` is damaged, with the reason (they count as not completed).
    pub unreadable: Vec<(String, String)>,
    /// Completed runs (those every figure and table is drawn from).
    pub completed: usize,
}

/// Finds a condition's runs under one controller of the study.
struct Lookup<'a> {
    groups: &'a [ConditionRuns<'a>],
    controller: &'a str,
}

impl<'a> Lookup<'a> {
    fn get(&self, gait: &str, payload_kg: f64, arm: ArmPreset) -> Option<&'a ConditionRuns<'a>> {
        self.groups.iter().find(|g| {
            g.condition.gait == gait
                && g.condition.payload_kg == payload_kg
                && g.condition.arm.preset() == Some(arm)
                && g.condition.controller == self.controller
        })
    }

    fn bar(&self, gait: &str, payload_kg: f64, arm: ArmPreset, metric: SummaryMetric) -> Bar {
        let group = self.get(gait, payload_kg, arm);
        Bar {
            stats: group.and_then(|g| g.stats(metric)),
            values: group.map_or(Vec::new(), |g| {
                g.completed
                    .iter()
                    .filter_map(|s| metric.value(&s.metrics))
                    .collect()
            }),
        }
    }

    fn delta(&self, gait: &str, payload_kg: f64, metric: SummaryMetric) -> Option<DesignDelta> {
        let ud = self
            .get(gait, payload_kg, ArmPreset::Underdamped)?
            .stats(metric)?;
        let d = self
            .get(gait, payload_kg, ArmPreset::Damped)?
            .stats(metric)?;
        Some(DesignDelta::new(ud, d))
    }
}

const ARMS: [ArmPreset; 2] = [ArmPreset::Damped, ArmPreset::Underdamped];

fn kg(p: f64) -> String {
    format!("{p} kg")
}

fn crawls(study: &Study) -> Vec<&str> {
    study
        .spec
        .gaits
        .iter()
        .map(|g| g.as_str())
        .filter(|g| *g != "trot")
        .collect()
}

/// The payload of the RMS figure: 2 kg, or the one nearest to it.
fn rms_payload(study: &Study) -> f64 {
    study
        .spec
        .payloads_kg
        .iter()
        .copied()
        .min_by(|a, b| (a - 2.0).abs().total_cmp(&(b - 2.0).abs()))
        .unwrap_or(2.0)
}

fn crawl_margin_figure(study: &Study, lookup: &Lookup) -> BarFigure {
    let metric = SummaryMetric::PctTimeMarginNearBoundary;
    BarFigure {
        title: "Crawls: time with ZMP margin < 0.04 m, D vs UD".into(),
        y_label: "time with margin < 0.04 m (%), lower is better".into(),
        series: figures::d_ud_styles(),
        panels: crawls(study)
            .into_iter()
            .map(|gait| BarPanel {
                title: gait.to_string(),
                groups: study
                    .spec
                    .payloads_kg
                    .iter()
                    .map(|&p| BarGroup {
                        label: kg(p),
                        bars: ARMS
                            .iter()
                            .map(|&a| lookup.bar(gait, p, a, metric))
                            .collect(),
                    })
                    .collect(),
            })
            .collect(),
        shared_y: true,
    }
}

fn arm_rms_figure(study: &Study, lookup: &Lookup) -> BarFigure {
    let p = rms_payload(study);
    let joints = [
        ("q1 (yaw)", SummaryMetric::RmsQ1Rad),
        ("q2 (pitch)", SummaryMetric::RmsQ2Rad),
        ("q3 (pitch)", SummaryMetric::RmsQ3Rad),
    ];
    BarFigure {
        title: format!("Arm oscillation RMS at {}, D vs UD", kg(p)),
        y_label: "RMS about the post-settling mean (rad), lower is better".into(),
        series: figures::d_ud_styles(),
        panels: joints
            .iter()
            .map(|(title, metric)| BarPanel {
                title: title.to_string(),
                groups: study
                    .spec
                    .gaits
                    .iter()
                    .map(|g| BarGroup {
                        label: g.to_string(),
                        bars: ARMS
                            .iter()
                            .map(|&a| lookup.bar(g.as_str(), p, a, *metric))
                            .collect(),
                    })
                    .collect(),
            })
            .collect(),
        // Different joints, different magnitudes: each panel its own range.
        shared_y: false,
    }
}

/// One design-map panel: caption, colour-bar title (quantity, unit), metric, gaits drawn.
struct DesignPanel<'a> {
    title: &'static str,
    value_label: &'static str,
    unit: &'static str,
    metric: SummaryMetric,
    rows: Vec<&'a str>,
}

/// The design map's three panels.
fn design_panels(study: &Study) -> [DesignPanel<'_>; 3] {
    let all: Vec<&str> = study.spec.gaits.iter().map(|g| g.as_str()).collect();
    [
        DesignPanel {
            title: "% time margin < 0.04 m (crawls)",
            value_label: "Δ time (percentage points)",
            unit: "percentage points",
            metric: SummaryMetric::PctTimeMarginNearBoundary,
            rows: crawls(study),
        },
        DesignPanel {
            title: "% time margin < 0 (crawls)",
            value_label: "Δ time (percentage points)",
            unit: "percentage points",
            metric: SummaryMetric::PctTimeMarginViolation,
            rows: crawls(study),
        },
        DesignPanel {
            title: "A13 (all gaits)",
            value_label: "Δ A13 (rad)",
            unit: "rad",
            metric: SummaryMetric::A13Rad,
            rows: all,
        },
    ]
}

/// The cells of one design-map panel: Delta = UD - D of the repetition means, one row per
/// gait, one column per payload (called once per panel; a study with more factors calls it
/// once per level and draws the maps side by side).
fn design_map(study: &Study, lookup: &Lookup, panel: &DesignPanel<'_>) -> HeatMap {
    HeatMap {
        title: panel.title.to_string(),
        value_label: panel.value_label.to_string(),
        rows_title: "gait".into(),
        cols_title: "payload".into(),
        cols: study.spec.payloads_kg.iter().map(|&p| kg(p)).collect(),
        cells: panel
            .rows
            .iter()
            .map(|g| {
                study
                    .spec
                    .payloads_kg
                    .iter()
                    .map(|&p| lookup.delta(g, p, panel.metric).map(|d| d.delta))
                    .collect()
            })
            .collect(),
        rows: panel.rows.iter().map(|g| g.to_string()).collect(),
        color_scale: None,
    }
}

/// The stem of the stability-metric design map: the near-edge and violation times under the
/// ZMP with the hook force, the contact forces' centre of pressure and the cart-table ZMP.
pub const STABILITY_MAP: &str = "design_map_stability";

/// The stability-metric design map's panels (crawls).
fn stability_panels(study: &Study) -> [DesignPanel<'_>; 4] {
    let panel = |title, metric| DesignPanel {
        title,
        value_label: "Δ time (percentage points)",
        unit: "percentage points",
        metric,
        rows: crawls(study),
    };
    [
        panel(
            "ZMP (hook force): % time margin < 0.04 m",
            SummaryMetric::PctTimeMarginNearBoundary,
        ),
        panel(
            "centre of pressure: % time margin < 0.04 m",
            SummaryMetric::PctTimeCopMarginNearBoundary,
        ),
        panel(
            "cart-table ZMP: % time margin < 0.04 m",
            SummaryMetric::CartZmpPctTimeMarginNearBoundary,
        ),
        panel(
            "cart-table ZMP: % time margin < 0",
            SummaryMetric::CartZmpPctTimeMarginViolation,
        ),
    ]
}

fn stability_map_figure(study: &Study, lookup: &Lookup) -> HeatMapFigure {
    HeatMapFigure {
        title: format!(
            "Design map by stability metric ({}): Δ = UD − D (mean over repetitions), Δ > 0: UD worse",
            lookup.controller
        ),
        maps: stability_panels(study)
            .iter()
            .map(|panel| design_map(study, lookup, panel))
            .collect(),
    }
}

fn design_map_figure(study: &Study, lookup: &Lookup) -> HeatMapFigure {
    HeatMapFigure {
        title: format!(
            "Design map ({}): Δ = UD − D (mean over repetitions), Δ > 0: UD worse",
            lookup.controller
        ),
        maps: design_panels(study)
            .iter()
            .map(|panel| design_map(study, lookup, panel))
            .collect(),
    }
}

/// The study's controllers (labels), in matrix order.
fn controllers(study: &Study) -> Vec<&str> {
    let mut out: Vec<&str> = Vec::new();
    for c in study.conditions() {
        if !out.contains(&c.controller.as_str()) {
            out.push(&c.controller);
        }
    }
    out
}

/// The controller of the single-controller figures: the first of the study.
fn primary_controller(study: &Study) -> &str {
    study
        .conditions()
        .first()
        .map_or("", |c| c.controller.as_str())
}

/// Gait, payload of the time-series figure.
fn time_series_condition(study: &Study) -> (String, f64) {
    let gait = if study.spec.gaits.iter().any(|g| g == "cc") {
        "cc".to_string()
    } else {
        study.spec.gaits[0].to_string()
    };
    let payload = if study.spec.payloads_kg.contains(&5.0) {
        5.0
    } else {
        study
            .spec
            .payloads_kg
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
    };
    (gait, payload)
}

fn decimate<T: Copy>(v: &[T]) -> impl Iterator<Item = T> + '_ {
    let step = v.len().div_ceil(MAX_POINTS_PER_LINE).max(1);
    v.iter().step_by(step).copied()
}

/// Strides of the zoomed time series ([`TIME_SERIES_ZOOM`]).
const ZOOM_STRIDES: f64 = 3.0;

/// The stem of the zoomed time series: `ZOOM_STRIDES` strides from the end of the transient,
/// every logged sample.
pub const TIME_SERIES_ZOOM: &str = "time_series_zoom";

/// Why the time-series figure (or its zoom) cannot be drawn.
#[derive(Debug)]
pub enum TimeSeriesMissing {
    /// The study has no repetition 0 of the condition drawn.
    NoRun {
        /// The gait.
        gait: String,
        /// The payload, kg.
        payload_kg: f64,
        /// The preset's label.
        arm: &'static str,
    },
    /// The run has no finished summary.
    NoSummary {
        /// The run's name.
        run: String,
    },
    /// The run has no log.
    NoLog {
        /// The run's name.
        run: String,
    },
    /// The log cannot be read.
    Log(StudyError),
    /// No log has a sample in the zoom's window, s.
    EmptyWindow {
        /// Start, s.
        from_s: f64,
        /// End, s.
        to_s: f64,
    },
}

impl std::fmt::Display for TimeSeriesMissing {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            TimeSeriesMissing::NoRun {
                gait,
                payload_kg,
                arm,
            } => write!(
                f,
                "the study has no run {gait} {} {arm} r0",
                kg(*payload_kg)
            ),
            TimeSeriesMissing::NoSummary { run } => write!(f, "run {run} has no summary"),
            TimeSeriesMissing::NoLog { run } => write!(f, "run {run} has no run.mcap"),
            TimeSeriesMissing::Log(e) => write!(f, "{e}"),
            TimeSeriesMissing::EmptyWindow { from_s, to_s } => {
                write!(f, "no log has a sample from {from_s} s to {to_s} s")
            }
        }
    }
}

impl std::error::Error for TimeSeriesMissing {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            TimeSeriesMissing::Log(e) => Some(e),
            _ => None,
        }
    }
}

/// The time-series figure: the whole run (decimated to [`MAX_POINTS_PER_LINE`]), or with
/// `zoom`, [`ZOOM_STRIDES`] strides of the gait from the end of the transient at full rate.
fn time_series_figure(
    folder: &StudyFolder,
    zoom: bool,
) -> Result<TimeSeriesFigure, TimeSeriesMissing> {
    let study = &folder.study;
    let (gait, payload) = time_series_condition(study);
    let mut panels: Vec<TimePanel> = ["q1 (yaw)", "q2 (pitch)", "q3 (pitch)"]
        .iter()
        .map(|j| TimePanel {
            title: format!("arm joint {j}"),
            y_label: "angle (rad)".into(),
            lines: Vec::new(),
            references: Vec::new(),
        })
        .collect();
    panels.push(TimePanel {
        title: "ZMP margin (ground truth)".into(),
        y_label: "margin (m), higher is safer".into(),
        lines: Vec::new(),
        references: vec![(0.04, "0.04 m".into()), (0.0, "0".into())],
    });
    let mut window = (0.0, 0.0);
    let mut samples_in_window = 0;
    for (series, arm) in ARMS.iter().enumerate() {
        let run = study
            .runs()
            .iter()
            .find(|r| {
                r.condition.gait == gait.as_str()
                    && r.condition.payload_kg == payload
                    && r.condition.arm.preset() == Some(*arm)
                    && r.condition.controller == primary_controller(study)
                    && r.repetition == 0
            })
            .ok_or_else(|| TimeSeriesMissing::NoRun {
                gait: gait.to_string(),
                payload_kg: payload,
                arm: arm.label(),
            })?;
        let name = &run.scenario.name;
        if !matches!(folder.state(run), RunState::Finished(_)) {
            return Err(TimeSeriesMissing::NoSummary { run: name.clone() });
        }
        let path = folder.run_dir(name).join("run.mcap");
        if !path.exists() {
            return Err(TimeSeriesMissing::NoLog { run: name.clone() });
        }
        let mut ts = read_time_series(&path).map_err(TimeSeriesMissing::Log)?;
        if zoom {
            let stride_s = 1.0 / crate::study::spec::stride_frequency_hz(&run.scenario);
            window = (
                study.spec.transient_s,
                study.spec.transient_s + ZOOM_STRIDES * stride_s,
            );
            let inside = |t: f64| t >= window.0 && t <= window.1;
            ts.arm_q_rad.retain(|(t, _)| inside(*t));
            ts.zmp_margin_m.retain(|(t, _)| inside(*t));
            // A run that ended before the window (a fall) draws no line there.
            samples_in_window += ts.arm_q_rad.len();
        }
        for (j, panel) in panels.iter_mut().take(3).enumerate() {
            panel.lines.push(Line {
                series,
                segments: vec![decimate(&ts.arm_q_rad).map(|(t, q)| (t, q[j])).collect()],
            });
        }
        let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for (t, m) in decimate(&ts.zmp_margin_m) {
            match m {
                Some(m) => segments.last_mut().expect("one segment").push((t, m)),
                None if !segments.last().is_some_and(Vec::is_empty) => segments.push(Vec::new()),
                None => {}
            }
        }
        panels[3].lines.push(Line { series, segments });
    }
    if zoom && samples_in_window == 0 {
        return Err(TimeSeriesMissing::EmptyWindow {
            from_s: window.0,
            to_s: window.1,
        });
    }
    let title = if zoom {
        format!(
            "{gait}, {}, repetition 0: D vs UD, {ZOOM_STRIDES} strides from t = {} s",
            kg(payload),
            window.0
        )
    } else {
        format!("{gait}, {}, repetition 0: D vs UD", kg(payload))
    };
    Ok(TimeSeriesFigure {
        title,
        transient_s: (!zoom).then_some(study.spec.transient_s),
        series: figures::d_ud_styles(),
        panels,
    })
}

/// Decimals of a metric in report.md: percentages of time to 0.01 percentage point (one 2 ms
/// sample is 0.004 % of 50 s), angles to 0.1 mrad, distances to 0.1 mm.
fn decimals(metric: SummaryMetric) -> usize {
    match metric {
        SummaryMetric::PctTimeMarginNearBoundary
        | SummaryMetric::PctTimeMarginViolation
        | SummaryMetric::PctTimeCopMarginNearBoundary
        | SummaryMetric::PctTimeStaticHookMarginNearBoundary
        | SummaryMetric::CartZmpPctTimeMarginNearBoundary
        | SummaryMetric::CartZmpPctTimeMarginViolation => 2,
        _ => 4,
    }
}

fn mean_std(s: Option<RepetitionStats>, metric: SummaryMetric) -> String {
    let d = decimals(metric);
    match s {
        None => "n/a".into(),
        Some(s) => match s.std_sample {
            Some(sd) => format!(
                "{} ± {}",
                figures::format_number(s.mean, d),
                figures::format_number(sd, d)
            ),
            None => figures::format_number(s.mean, d),
        },
    }
}

/// A signed number at the metric's precision, never "-0".
fn signed_number(v: f64, metric: SummaryMetric) -> String {
    let d = decimals(metric);
    let text = figures::format_number(v, d);
    if v > 0.0 && text != figures::format_number(0.0, d) {
        format!("+{text}")
    } else {
        text
    }
}

/// A design-map difference with its standard error, Welch's 95 % interval and p-value.
fn signed(delta: &DesignDelta, metric: SummaryMetric) -> String {
    let text = signed_number(delta.delta, metric);
    match (delta.delta_std_error, delta.welch) {
        (Some(se), Some(w)) => format!(
            "{text} ± {} [{}, {}] p = {}",
            figures::format_number(se, decimals(metric)),
            signed_number(w.ci95.0, metric),
            signed_number(w.ci95.1, metric),
            format_p(w.p_value)
        ),
        (Some(se), None) => format!("{text} ± {}", figures::format_number(se, decimals(metric))),
        _ => text,
    }
}

/// A p-value with two significant digits (`< 0.001` below it).
fn format_p(p: f64) -> String {
    if p < 0.001 {
        "< 0.001".into()
    } else if p < 0.01 {
        format!("{p:.4}")
    } else {
        format!("{p:.2}")
    }
}

fn markdown(
    folder: &StudyFolder,
    groups: &[ConditionRuns<'_>],
    lookup: &Lookup,
    not_completed: &[(String, String)],
    time_series_missing: &Option<String>,
    zoom_drawn: bool,
    grid_md: Option<&str>,
) -> String {
    let study = &folder.study;
    let total = study.runs().len();
    let mut md = String::new();
    let _ = writeln!(md, "# Study `{}`\n", study.spec.name);
    let _ = writeln!(
        md,
        "Fingerprint `{}`; {} of {total} runs completed ({} gaits x {} payloads x {} arm \
         configurations x {} repetitions, {} s each, metrics after {} s). Statistics use the \
         completed runs only.\n",
        study.fingerprint(),
        total - not_completed.len(),
        study.spec.gaits.len(),
        study.spec.payloads_kg.len(),
        study
            .conditions()
            .iter()
            .filter(|c| c.gait == study.spec.gaits[0]
                && c.payload_kg == study.spec.payloads_kg[0]
                && c.controller == primary_controller(study))
            .count(),
        study.spec.repetitions,
        study.spec.duration_s,
        study.spec.transient_s
    );
    if !not_completed.is_empty() {
        let _ = writeln!(
            md,
            "Runs that did not complete (left out of every statistic):\n"
        );
        for (name, state) in not_completed {
            let _ = writeln!(md, "- `{name}`: {state}");
        }
        md.push('\n');
    }
    if let Some(grid_md) = grid_md {
        md.push_str(grid_md);
    }
    if let Some(p) = pressure::section(groups, &crawls(study), &study.spec.payloads_kg) {
        md.push_str(&p);
    }
    if study.spec.arm_presets().is_empty() {
        let _ = writeln!(
            md,
            "The study runs no preset (`arms`): the D vs UD figures and the design map are left \
             out.\n"
        );
        if let Some(section) = events::section(groups) {
            md.push_str(&section);
        }
        md.push_str(&conditions_table(groups));
        return md;
    }
    let captions = [
        "Crawls: % time with ZMP margin < 0.04 m (bar: mean, whisker: ± 1 sample std, dots: repetitions).",
        "Arm oscillation RMS of q1, q2, q3, every gait, D vs UD.",
        "Design map: Δ = UD − D of the repetition means.",
        "Representative time series, D vs UD: arm joints and ZMP margin.",
    ];
    let arm_rms = arm_rms_stem(study);
    let stems = [FIGURES[0], arm_rms.as_str(), FIGURES[2], FIGURES[3]];
    for (stem, caption) in stems.iter().zip(captions) {
        if *stem == FIGURES[3] {
            if let Some(why) = time_series_missing {
                let _ = writeln!(md, "## {caption}\n\nNot drawn: {why}.\n");
                continue;
            }
        }
        let _ = writeln!(
            md,
            "## {caption}\n\n![{stem}]({stem}.png)\n\n[SVG]({stem}.svg)\n"
        );
        if *stem == FIGURES[3] && zoom_drawn {
            let _ = writeln!(
                md,
                "The same runs, {ZOOM_STRIDES} strides from the end of the transient at the \
                 logged rate: ![{z}]({z}.png) [SVG]({z}.svg)\n",
                z = TIME_SERIES_ZOOM
            );
        }
    }
    let _ = writeln!(
        md,
        "## Design map values\n\nEach cell: Δ = UD − D of the repetition means, ± its \
         standard error, [Welch's 95 % confidence interval] and Welch's two-sided p-value of \
         \"no difference\". The D and UD runs have their own seeds, so the comparison is \
         unpaired; with {} repetitions a side the interval is wide, and a p-value is one test \
         among the map's many cells (no correction for multiple comparisons).\n",
        study.spec.repetitions
    );
    let stability = if crawls(study).is_empty() {
        Vec::new()
    } else {
        let _ = writeln!(
            md,
            "Design map by stability metric (crawls): ![{STABILITY_MAP}]({STABILITY_MAP}.png) \
             [SVG]({STABILITY_MAP}.svg)\n"
        );
        stability_panels(study).into_iter().skip(1).collect()
    };
    for DesignPanel {
        title,
        unit,
        metric,
        rows,
        ..
    } in design_panels(study).into_iter().chain(stability)
    {
        let _ = writeln!(md, "Δ {title}, {unit}\n");
        let mut head = String::from("| gait |");
        let mut rule = String::from("|---|");
        for p in &study.spec.payloads_kg {
            let _ = write!(head, " {} |", kg(*p));
            rule.push_str("---|");
        }
        let _ = writeln!(md, "{head}\n{rule}");
        for g in rows {
            let mut row = format!("| {g} |");
            for &p in &study.spec.payloads_kg {
                let cell = match lookup.delta(g, p, metric) {
                    None => "n/a".to_string(),
                    Some(d) => signed(&d, metric),
                };
                let _ = write!(row, " {cell} |");
            }
            let _ = writeln!(md, "{row}");
        }
        md.push('\n');
    }
    let ctrls = controllers(study);
    if ctrls.len() > 1 {
        let _ = writeln!(
            md,
            "## Controllers compared: design maps\n\nThe figures above are for `{}`. Design \
             maps of every controller of the study, side by side:\n",
            primary_controller(study)
        );
        let mut head = String::from("|");
        let mut rule = String::from("|");
        let mut imgs = String::from("|");
        for c in &ctrls {
            let stem = format!("{}_{c}", FIGURES[2]);
            let _ = write!(head, " `{c}` |");
            rule.push_str("---|");
            let _ = write!(imgs, " ![{stem}]({stem}.png) [SVG]({stem}.svg) |");
        }
        let _ = writeln!(md, "{head}\n{rule}\n{imgs}\n");
    }
    if let Some(section) = robustness::section(study, groups) {
        md.push_str(&section);
    }
    if let Some(section) = settling::section(study, groups) {
        md.push_str(&section);
    }
    if let Some(section) = events::section(groups) {
        md.push_str(&section);
    }
    md.push_str(&conditions_table(groups));
    md
}

/// The conditions table of `report.md`.
fn conditions_table(groups: &[ConditionRuns<'_>]) -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Conditions (mean ± sample std over completed repetitions; full table: `../table.csv`)\n\n\
         RMS about the mean removes each joint's post-transient mean; RMS about the equilibrium \
         (eq) is taken about the arm's static carrying pose, so a joint that parks away from it \
         shows there (and in its mean).\n"
    );
    let _ = writeln!(
        md,
        "| gait | payload | arm | controller | n | RMS q1 (rad) | RMS q2 (rad) | RMS q3 (rad) | \
         A13 (rad) | mean q1 (rad) | mean q3 (rad) | A13 eq (rad) | % < 0.04 m | % < 0 | \
         margin mean (m) | cart-table % < 0.04 m | cart-table % < 0 | CoP % < 0.04 m |\n\
         |---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for g in groups {
        let c = g.condition;
        let _ = write!(
            md,
            "| {} | {} | {} | {} | {} |",
            c.gait,
            kg(c.payload_kg),
            c.arm.label(),
            c.controller,
            g.completed.len()
        );
        for m in [
            SummaryMetric::RmsQ1Rad,
            SummaryMetric::RmsQ2Rad,
            SummaryMetric::RmsQ3Rad,
            SummaryMetric::A13Rad,
            SummaryMetric::MeanQ1Rad,
            SummaryMetric::MeanQ3Rad,
            SummaryMetric::A13EqRad,
            SummaryMetric::PctTimeMarginNearBoundary,
            SummaryMetric::PctTimeMarginViolation,
            SummaryMetric::ZmpMarginMeanM,
            SummaryMetric::CartZmpPctTimeMarginNearBoundary,
            SummaryMetric::CartZmpPctTimeMarginViolation,
            SummaryMetric::PctTimeCopMarginNearBoundary,
        ] {
            let _ = write!(md, " {} |", mean_std(g.stats(m), m));
        }
        md.push('\n');
    }
    md
}

/// Writes the figures and `report.md` into `dir/report/` (see the module docs).
pub fn report(dir: &Path) -> Result<ReportOutput, StudyError> {
    let folder = StudyFolder::open(dir)?;
    if folder.study.spec.push_envelope.is_some() {
        return envelope::envelope_report(&folder, dir);
    }
    let states = folder.states();
    let groups = group_by_condition(&folder, &states);
    let lookup = Lookup {
        groups: &groups,
        controller: primary_controller(&folder.study),
    };
    // Two reports of one folder, or a report and a merge into it, exclude each other.
    let _lock = pacc_sim::output::FolderLock::report(dir).map_err(super::folder::lock_error)?;
    let out = super::folder::inside(dir, Path::new("report"), true)?;
    let not_completed: Vec<(String, String)> = states
        .iter()
        .filter(|(_, s)| !matches!(s, RunState::Finished(x) if x.outcome == pacc_sim::summary::Outcome::Completed))
        .map(|(r, s)| {
            let detail = match s {
                RunState::Missing => "missing".into(),
                _ => format!("{} ({})", state_label(s), state_detail(s)),
            };
            (r.scenario.name.clone(), detail)
        })
        .collect();
    let study = &folder.study;
    let mut files = Vec::new();
    let mut presets_missing = None;
    let grid_md = match &study.grid {
        Some(g) => {
            let (md, missing) = grid_report(study, g, &groups, dir, &out, &mut files)?;
            presets_missing = missing;
            Some(md)
        }
        None => None,
    };
    let has_presets = !study.spec.arm_presets().is_empty();
    if has_presets {
        files.extend(render(
            &crawl_margin_figure(study, &lookup),
            &out,
            FIGURES[0],
        )?);
        files.extend(render(
            &arm_rms_figure(study, &lookup),
            &out,
            &arm_rms_stem(study),
        )?);
        files.extend(render(
            &design_map_figure(study, &lookup),
            &out,
            FIGURES[2],
        )?);
        if !crawls(study).is_empty() {
            files.extend(render(
                &stability_map_figure(study, &lookup),
                &out,
                STABILITY_MAP,
            )?);
        }
    }
    let ctrls = controllers(study);
    if has_presets && ctrls.len() > 1 {
        for c in &ctrls {
            let lookup = Lookup {
                groups: &groups,
                controller: c,
            };
            let stem = format!("{}_{c}", FIGURES[2]);
            files.extend(render(&design_map_figure(study, &lookup), &out, &stem)?);
        }
    }
    let mut zoom_drawn = false;
    let time_series_missing = if !has_presets {
        Some("the study runs no preset".to_string())
    } else {
        match time_series_figure(&folder, false) {
            Ok(fig) => {
                files.extend(render(&fig, &out, FIGURES[3])?);
                // A log that ends before the window (a short run) leaves the zoom out.
                if let Ok(zoom) = time_series_figure(&folder, true) {
                    files.extend(render(&zoom, &out, TIME_SERIES_ZOOM)?);
                    zoom_drawn = true;
                }
                None
            }
            Err(why) => Some(why.to_string()),
        }
    };
    let md_path = out.join("report.md");
    let md = markdown(
        &folder,
        &groups,
        &lookup,
        &not_completed,
        &time_series_missing,
        zoom_drawn,
        grid_md.as_deref(),
    );
    write_atomic(&md_path, &md)?;
    files.push(md_path);
    let unreadable = states
        .iter()
        .filter_map(|(r, s)| match s {
            RunState::Unreadable(why) => Some((r.scenario.name.clone(), why.clone())),
            _ => None,
        })
        .collect();
    Ok(ReportOutput {
        dir: out,
        files,
        completed: states.len() - not_completed.len(),
        not_completed,
        time_series_missing,
        presets_missing,
        unreadable,
    })
}

/// Draws the grid's figures into `out` (adding them to `files`) and returns its part of
/// `report.md`, and why the presets are not marked when the study folder `dir` has no usable
/// `presets.csv` for a target grid (a stiffness x damping grid marks them from its scenarios).
fn grid_report(
    study: &Study,
    g: &super::grid::ImpedanceGrid,
    groups: &[ConditionRuns<'_>],
    dir: &Path,
    out: &Path,
    files: &mut Vec<PathBuf>,
) -> Result<(String, Option<String>), StudyError> {
    let controller = primary_controller(study);
    let lookup = grid::GridLookup { groups, controller };
    let (recorded, presets_missing) = match g.kind {
        super::grid::GridKind::Impedance => (None, None),
        _ => match super::presets::read_presets(dir) {
            Ok(rows) => (Some(rows), None),
            Err(e) => (None, Some(e.to_string())),
        },
    };
    let presets = grid::preset_map(study, g, controller, recorded.as_deref());
    for spec in &grid::GRID_MAPS {
        if spec.crawls_only && crawls(study).is_empty() {
            continue;
        }
        let fig = grid::grid_map_figure(study, g, &lookup, &presets, spec);
        files.extend(render(&fig, out, spec.stem)?);
    }
    let guide = grid::tuning_guide(study, g, &lookup, &presets);
    let pred = grid::predictions(groups, controller);
    let drawn = pred.iter().any(|p| !p.rms.is_empty());
    if drawn {
        files.extend(render(
            &grid::prediction_figure(study, &pred),
            out,
            grid::PREDICTION_FIGURES[0],
        )?);
    }
    let marks = grid::preset_harmonic_marks(groups, controller);
    if drawn {
        files.extend(render(
            &grid::transmissibility_figure(g, &pred, &marks),
            out,
            grid::PREDICTION_FIGURES[1],
        )?);
    }
    let md = grid::markdown(
        study,
        g,
        controller,
        &presets,
        presets_missing.as_deref(),
        &guide,
        &pred,
        &marks,
        drawn,
    );
    Ok((md, presets_missing))
}
