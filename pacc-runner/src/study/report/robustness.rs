//! Which conclusions of a study hold under every variant it runs: the controllers (profiles,
//! which include the crawl timing), the footfall-order variants (the study text's orders and the
//! ones the lab's gait generator executes) and the stability metric (the ZMP with the hook
//! force, the centre of pressure of the contact forces, the cart-table ZMP).
//!
//! A conclusion here is a design-map statement about the crawls at one payload: the sign of
//! Delta = UD - D of a metric for each crawl, and the crawls' ranking by that Delta. Crawls of
//! the two order variants are matched by their base name (`bdc` and `bdc_lab` are the same
//! crawl in the two orders).

use super::{controllers, kg, Lookup};
use crate::study::spec::Study;
use crate::study::tables::{metric_column, ConditionRuns};
use pacc_metrics::SummaryMetric;
use std::fmt::Write as _;

/// The metrics whose conclusions the table follows: the near-edge and violation times under
/// each stability metric, the minimum margin, and the arm's oscillation index.
pub const ROBUSTNESS_METRICS: [SummaryMetric; 8] = [
    SummaryMetric::PctTimeMarginNearBoundary,
    SummaryMetric::PctTimeMarginViolation,
    SummaryMetric::PctTimeCopMarginNearBoundary,
    SummaryMetric::CartZmpPctTimeMarginNearBoundary,
    SummaryMetric::CartZmpPctTimeMarginViolation,
    SummaryMetric::ZmpMarginMinM,
    SummaryMetric::CartZmpMarginMinM,
    SummaryMetric::A13Rad,
];

/// The stability metrics compared for the same quantity (% time near an edge).
const NEAR_EDGE_BY_METRIC: [(&str, SummaryMetric); 3] = [
    ("ZMP", SummaryMetric::PctTimeMarginNearBoundary),
    ("CoP", SummaryMetric::PctTimeCopMarginNearBoundary),
    (
        "cart-table ZMP",
        SummaryMetric::CartZmpPctTimeMarginNearBoundary,
    ),
];

/// A crawl's base name (`bdc_lab` -> `bdc`) and whether it is in the lab's executed order.
pub fn crawl_base(gait: &str) -> (&str, bool) {
    match gait.strip_suffix("_lab") {
        Some(base) => (base, true),
        None => (gait, false),
    }
}

/// One variant of the study: a controller and a footfall-order family.
#[derive(Debug, Clone, PartialEq)]
pub struct Variant {
    /// The controller's label.
    pub controller: String,
    /// The lab's executed orders (`_lab` gaits) rather than the text's.
    pub lab_order: bool,
    /// The variant's crawls, in the study's gait order.
    pub crawls: Vec<String>,
}

impl Variant {
    /// `pacc, text orders`, `upstream, lab orders`, ...
    pub fn label(&self) -> String {
        let order = if self.lab_order { "lab" } else { "text" };
        format!("{}, {order} orders", self.controller)
    }

    /// The variant's crawls by base name, in a shared order.
    fn bases(&self) -> Vec<&str> {
        self.crawls.iter().map(|g| crawl_base(g).0).collect()
    }
}

/// The study's variants: every controller x every order family that has crawls.
pub fn variants(study: &Study) -> Vec<Variant> {
    let crawls: Vec<&str> = study
        .spec
        .gaits
        .iter()
        .map(|g| g.as_str())
        .filter(|g| *g != "trot")
        .collect();
    let mut out = Vec::new();
    for c in controllers(study) {
        for lab_order in [false, true] {
            let mine: Vec<String> = crawls
                .iter()
                .filter(|g| crawl_base(g).1 == lab_order)
                .map(|g| g.to_string())
                .collect();
            if !mine.is_empty() {
                out.push(Variant {
                    controller: c.to_string(),
                    lab_order,
                    crawls: mine,
                });
            }
        }
    }
    out
}

/// One row of the robustness table: a metric at one payload, across the study's variants.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustnessRow {
    /// The metric.
    pub metric: SummaryMetric,
    /// Payload, kg.
    pub payload_kg: f64,
    /// The crawls' base names, in the order of `signs`.
    pub crawls: Vec<String>,
    /// Per variant: the crawls (base names) ordered by Delta = UD - D, largest first (`None`
    /// when a crawl has no Delta in that variant).
    pub ranking: Vec<Option<Vec<String>>>,
    /// Per variant: the sign of each crawl's Delta: `+` or `-` when it is more than two
    /// standard errors from zero, `~` when it is not (`0` when both are zero), `?` when
    /// undefined.
    pub signs: Vec<Vec<char>>,
}

impl RobustnessRow {
    /// Whether every variant ranks the crawls the same way.
    pub fn ranking_holds(&self) -> bool {
        self.ranking.iter().all(|r| r.is_some()) && self.ranking.windows(2).all(|w| w[0] == w[1])
    }

    /// Whether no crawl's Delta is clearly positive in one variant and clearly negative in
    /// another (`~` and `0` agree with either sign).
    pub fn signs_hold(&self) -> bool {
        self.signs.iter().all(|s| !s.contains(&'?'))
            && (0..self.crawls.len()).all(|k| !opposite(self.signs.iter().map(|s| s[k])))
    }

    /// Whether every variant has the same crawl at the top of its ranking.
    pub fn top_holds(&self) -> bool {
        let tops: Vec<Option<&String>> = self
            .ranking
            .iter()
            .map(|r| r.as_ref().and_then(|r| r.first()))
            .collect();
        tops.iter().all(|t| t.is_some()) && tops.windows(2).all(|w| w[0] == w[1])
    }
}

/// Whether the signs contain both a clear `+` and a clear `-`.
fn opposite(signs: impl Iterator<Item = char>) -> bool {
    let (mut plus, mut minus) = (false, false);
    for s in signs {
        plus |= s == '+';
        minus |= s == '-';
    }
    plus && minus
}

/// The sign of a Delta: `+`/`-` beyond two standard errors, `~` within them, `0` when it and its
/// error vanish, `?` undefined.
fn sign(delta: Option<(f64, Option<f64>)>) -> char {
    match delta {
        None => '?',
        Some((x, se)) => {
            let band = 2.0 * se.unwrap_or(0.0);
            if x.abs() < 1e-9 && band < 1e-9 {
                '0'
            } else if x.abs() <= band {
                '~'
            } else if x > 0.0 {
                '+'
            } else {
                '-'
            }
        }
    }
}

/// The Deltas of one variant's crawls (in the shared base-name order `bases`), with their
/// standard errors.
fn deltas(
    groups: &[ConditionRuns<'_>],
    variant: &Variant,
    bases: &[&str],
    payload_kg: f64,
    metric: SummaryMetric,
) -> Vec<Option<(f64, Option<f64>)>> {
    let lookup = Lookup {
        groups,
        controller: &variant.controller,
    };
    bases
        .iter()
        .map(|base| {
            let gait = variant.crawls.iter().find(|g| crawl_base(g).0 == *base)?;
            lookup
                .delta(gait, payload_kg, metric)
                .map(|d| (d.delta, d.delta_std_error))
        })
        .collect()
}

/// The robustness table: for every metric of [`ROBUSTNESS_METRICS`] and payload, the crawls'
/// ranking by Delta and the sign of each Delta in each variant.
pub fn robustness_table(study: &Study, groups: &[ConditionRuns<'_>]) -> Vec<RobustnessRow> {
    let vars = variants(study);
    let Some(first) = vars.first() else {
        return Vec::new();
    };
    let bases = first.bases();
    let mut rows = Vec::new();
    for metric in ROBUSTNESS_METRICS {
        for &p in &study.spec.payloads_kg {
            let mut ranking = Vec::new();
            let mut signs = Vec::new();
            for v in &vars {
                let d = deltas(groups, v, &bases, p, metric);
                signs.push(d.iter().copied().map(sign).collect());
                let values = d.iter().map(|x| x.map(|(v, _)| v));
                ranking.push(values.collect::<Option<Vec<f64>>>().map(|d| {
                    let mut order: Vec<usize> = (0..d.len()).collect();
                    order.sort_by(|&a, &b| d[b].total_cmp(&d[a]));
                    order.into_iter().map(|i| bases[i].to_string()).collect()
                }));
            }
            rows.push(RobustnessRow {
                metric,
                payload_kg: p,
                crawls: bases.iter().map(|b| b.to_string()).collect(),
                ranking,
                signs,
            });
        }
    }
    rows
}

/// The conclusions that change between variants, one sentence each: a crawl whose Delta is
/// clearly positive in one variant and clearly negative in another, or a change of the crawl
/// that the underdamped arm affects most (the top of the ranking).
pub fn changed_conclusions(vars: &[Variant], rows: &[RobustnessRow]) -> Vec<String> {
    let mut out = Vec::new();
    for row in rows {
        let metric = metric_column(row.metric);
        for (k, crawl) in row.crawls.iter().enumerate() {
            let per_variant: Vec<char> = row.signs.iter().map(|s| s[k]).collect();
            if per_variant.contains(&'?') || !opposite(per_variant.iter().copied()) {
                continue;
            }
            let parts: Vec<String> = vars
                .iter()
                .zip(&per_variant)
                .map(|(v, s)| format!("{s} ({})", v.label()))
                .collect();
            out.push(format!(
                "`{metric}` at {}: the sign of {crawl}'s Δ changes: {}",
                kg(row.payload_kg),
                parts.join(", ")
            ));
        }
        if !row.top_holds() && row.ranking.iter().all(|r| r.is_some()) {
            let parts: Vec<String> = vars
                .iter()
                .zip(&row.ranking)
                .map(|(v, r)| {
                    format!(
                        "{} ({})",
                        r.as_deref().unwrap_or(&[]).join(" > "),
                        v.label()
                    )
                })
                .collect();
            out.push(format!(
                "`{metric}` at {}: the crawl with the largest Δ changes: {}",
                kg(row.payload_kg),
                parts.join("; ")
            ));
        }
    }
    out
}

/// The `report.md` section: the table, the changed conclusions, and the stability metrics
/// compared. `None` for a study with a single variant and nothing to compare.
pub fn section(study: &Study, groups: &[ConditionRuns<'_>]) -> Option<String> {
    let vars = variants(study);
    if vars.is_empty() {
        return None;
    }
    let rows = robustness_table(study, groups);
    let mut md = String::new();
    if vars.len() > 1 {
        let bases = vars[0].bases().join(", ");
        let _ = writeln!(
            md,
            "## Robustness of the conclusions across variants\n\nVariants: {}. For every \
             metric and payload: the crawls ranked by Delta = UD - D (largest first) and the \
             sign of each crawl's Delta (in the order {bases}; a `_lab` crawl counts as its \
             text-order namesake; `+`/`-` beyond two standard errors, `~` within them), in \
             each variant; the ranking holds when it is the same in every variant, the signs \
             hold when no Delta is clearly positive in one variant and clearly negative in \
             another. A variant's controller sets its crawl timing.\n",
            vars.iter()
                .map(|v| format!("`{}`", v.label()))
                .collect::<Vec<_>>()
                .join(", ")
        );
        let mut head = String::from("| metric | payload |");
        let mut rule = String::from("|---|---|");
        for v in &vars {
            let _ = write!(head, " ranking {} | signs |", v.label());
            rule.push_str("---|---|");
        }
        let _ = writeln!(md, "{head} ranking holds | signs hold |\n{rule}---|---|");
        for row in &rows {
            let _ = write!(
                md,
                "| {} | {} |",
                metric_column(row.metric),
                kg(row.payload_kg)
            );
            for (rank, signs) in row.ranking.iter().zip(&row.signs) {
                let rank = rank.as_ref().map_or("n/a".to_string(), |r| r.join(" > "));
                let signs: String = signs.iter().collect();
                let _ = write!(md, " {rank} | {signs} |");
            }
            let yes = |b: bool| if b { "yes" } else { "no" };
            let _ = writeln!(
                md,
                " {} | {} |",
                yes(row.ranking_holds()),
                yes(row.signs_hold())
            );
        }
        md.push('\n');
        let changed = changed_conclusions(&vars, &rows);
        if changed.is_empty() {
            let _ = writeln!(
                md,
                "No crawl's Delta is clearly positive in one variant and clearly negative in \
                 another, and the same crawl leads every ranking.\n"
            );
        } else {
            let _ = writeln!(
                md,
                "Conclusions that change between variants (a Delta clearly positive in one and \
                 clearly negative in another, or another crawl at the top of the ranking):\n"
            );
            for line in &changed {
                let _ = writeln!(md, "- {line}");
            }
            md.push('\n');
        }
    }
    let _ = writeln!(
        md,
        "## The stability metric: ZMP, centre of pressure, cart-table ZMP\n\nThe sign of each \
         crawl's Delta = UD - D of the % time near an edge (margin < 0.04 m) under the three \
         stability metrics (the study's ZMP with the hook force, the contact forces' centre of \
         pressure, the cart-table ZMP of the study's controller code), per variant and \
         payload (`~`: within two standard errors of zero); `yes` when no crawl's Delta is \
         clearly positive under one metric and clearly negative under another.\n"
    );
    let bases = vars[0].bases();
    let _ = writeln!(
        md,
        "| variant | payload | {} | agree |\n|---|---|{}---|",
        NEAR_EDGE_BY_METRIC
            .iter()
            .map(|(name, _)| format!("{name} ({})", bases.join(", ")))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(NEAR_EDGE_BY_METRIC.len())
    );
    for v in &vars {
        for &p in &study.spec.payloads_kg {
            let signs: Vec<String> = NEAR_EDGE_BY_METRIC
                .iter()
                .map(|(_, m)| {
                    deltas(groups, v, &bases, p, *m)
                        .into_iter()
                        .map(sign)
                        .collect()
                })
                .collect();
            let agree = !signs.iter().any(|s| s.contains('?'))
                && (0..bases.len())
                    .all(|k| !opposite(signs.iter().map(|s| s.chars().nth(k).unwrap_or('?'))));
            let _ = writeln!(
                md,
                "| {} | {} | {} | {} |",
                v.label(),
                kg(p),
                signs.join(" | "),
                if agree { "yes" } else { "no" }
            );
        }
    }
    md.push('\n');
    Some(md)
}
