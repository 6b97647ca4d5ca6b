//! The report of a push-recovery envelope study: polar plots of the largest push survived per
//! direction, and their table, read from the sweep's `envelope.csv`.

use super::figures::{
    d_ud_styles, e, header, render, sz, text_style, DrawResult, Figure, SeriesStyle, GRID, KEY_INK,
};
use super::ReportOutput;
use crate::study::envelope::ENVELOPE_FILE;
use crate::study::error::StudyError;
use crate::study::folder::{inside, write_atomic, StudyFolder};
use pacc_sim::output::read::{read_text_capped, Links};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::fmt::Write as _;
use std::path::Path;

/// Largest `envelope.csv` read, bytes.
const MAX_TABLE_BYTES: u64 = 16 << 20;

/// One row of `envelope.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopeRow {
    /// Gait name.
    pub gait: String,
    /// Payload, kg.
    pub payload_kg: f64,
    /// Arm label (`D`, `UD`, a grid point).
    pub arm: String,
    /// Controller label.
    pub controller: String,
    /// Direction, degrees counter-clockwise from straight ahead.
    pub direction_deg: f64,
    /// Largest force survived, N.
    pub survived_n: f64,
    /// Smallest force that ended the run, N (`None`: the maximum was survived).
    pub failed_n: Option<f64>,
    /// The bisection ended (no probe without a summary).
    pub complete: bool,
}

/// Parses `envelope.csv`; an error names the line.
pub fn parse_envelope_csv(text: &str, file: &str) -> Result<Vec<EnvelopeRow>, StudyError> {
    let bad = |line: usize, message: String| StudyError::Report {
        what: format!("{file}, line {line}"),
        message,
    };
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').collect();
        if f.len() != 11 {
            return Err(bad(i + 1, format!("{} fields, expected 11", f.len())));
        }
        let num = |k: usize| {
            f[k].parse::<f64>().map_err(|_| {
                bad(
                    i + 1,
                    format!("field {} = {:?} is not a number", k + 1, f[k]),
                )
            })
        };
        rows.push(EnvelopeRow {
            gait: f[0].to_string(),
            payload_kg: num(1)?,
            arm: f[2].to_string(),
            controller: f[3].to_string(),
            direction_deg: num(4)?,
            survived_n: num(5)?,
            failed_n: if f[6].is_empty() { None } else { Some(num(6)?) },
            complete: f[10] == "true",
        });
    }
    Ok(rows)
}

/// One polar panel: a gait, payload and controller, one closed curve per arm.
#[derive(Debug, Clone)]
pub struct PolarPanel {
    /// Caption.
    pub title: String,
    /// Per arm (in the series order): (direction deg, survived N, censored) points.
    pub curves: Vec<Vec<(f64, f64, bool)>>,
}

/// Polar plots side by side, sharing the radial scale.
#[derive(Debug, Clone)]
pub struct PolarFigure {
    /// Figure title.
    pub title: String,
    /// What the marks mean.
    pub key: String,
    /// Series (arms).
    pub series: Vec<SeriesStyle>,
    /// Panels, left to right and top to bottom, [`PANELS_PER_ROW`] a row.
    pub panels: Vec<PolarPanel>,
    /// The radial axis' end, N (the largest force tried).
    pub max_n: f64,
}

/// Most polar panels side by side; more conditions wrap to further rows (eight conditions in
/// one row made a figure 5120 px wide).
pub const PANELS_PER_ROW: usize = 4;

impl PolarFigure {
    /// (rows, columns) of the panel grid.
    fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().max(1);
        let cols = n.min(PANELS_PER_ROW);
        (n.div_ceil(cols), cols)
    }
}

impl Figure for PolarFigure {
    fn size(&self) -> (u32, u32) {
        let (rows, cols) = self.grid();
        (
            (640 * cols as u32).max(1200),
            sz(22) + 40 + 620 * rows as u32,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let body = header(root, &self.title, &self.series, &self.key)?;
        let cells = body.split_evenly(self.grid());
        for (panel, area) in self.panels.iter().zip(&cells) {
            draw_polar_panel(area, panel, &self.series, self.max_n)?;
        }
        Ok(())
    }
}

/// Radial ticks: 4 rings up to `max_n`.
fn rings(max_n: f64) -> Vec<f64> {
    (1..=4).map(|k| max_n * k as f64 / 4.0).collect()
}

fn draw_polar_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &PolarPanel,
    series: &[SeriesStyle],
    max_n: f64,
) -> DrawResult {
    let (w, h) = area.dim_in_pixel();
    let caption = text_style(sz(16), Pos::new(HPos::Center, VPos::Top));
    area.draw(&Text::new(panel.title.clone(), (w as i32 / 2, 4), caption))
        .map_err(e)?;
    let top = sz(16) as i32 + 16;
    let radius_px = ((w as i32).min(h as i32 - top) / 2 - 46).max(20) as f64;
    let (cx, cy) = (w as f64 / 2.0, top as f64 + radius_px + 24.0);
    // Screen position of a force at a direction: ahead (0 deg) is up, the robot's left (90
    // deg) to the left, as seen from above.
    let at = |deg: f64, n: f64| {
        let a = deg.to_radians();
        let r = radius_px * (n / max_n).clamp(0.0, 1.0);
        (
            (cx - r * a.sin()).round() as i32,
            (cy - r * a.cos()).round() as i32,
        )
    };
    for (k, ring) in rings(max_n).iter().enumerate() {
        let pts: Vec<(i32, i32)> = (0..=72).map(|i| at(i as f64 * 5.0, *ring)).collect();
        area.draw(&PathElement::new(pts, GRID.stroke_width(1)))
            .map_err(e)?;
        let label = text_style(sz(11), Pos::new(HPos::Left, VPos::Bottom)).color(&KEY_INK);
        // Along 22.5 deg (between ahead and 45 deg), clear of the spokes' labels.
        let (x, y) = at(22.5, *ring);
        let text = if k == 3 {
            format!("{ring:.0} N")
        } else {
            format!("{ring:.0}")
        };
        area.draw(&Text::new(text, (x + 3, y), label)).map_err(e)?;
    }
    for deg in (0..360).step_by(45) {
        let d = deg as f64;
        area.draw(&PathElement::new(
            vec![at(d, 0.0), at(d, max_n)],
            GRID.stroke_width(1),
        ))
        .map_err(e)?;
        let (x, y) = at(d, max_n * 1.13);
        let label = text_style(sz(12), Pos::new(HPos::Center, VPos::Center)).color(&KEY_INK);
        let name = match deg {
            0 => "ahead".to_string(),
            90 => "left".to_string(),
            180 => "back".to_string(),
            270 => "right".to_string(),
            _ => format!("{deg}\u{b0}"),
        };
        area.draw(&Text::new(name, (x, y), label)).map_err(e)?;
    }
    for (curve, style) in panel.curves.iter().zip(series) {
        if curve.is_empty() {
            continue;
        }
        let mut pts: Vec<(i32, i32)> = curve.iter().map(|(d, n, _)| at(*d, *n)).collect();
        pts.push(pts[0]);
        area.draw(&PathElement::new(pts, style.color.stroke_width(3)))
            .map_err(e)?;
        for (d, n, censored) in curve {
            let p = at(*d, *n);
            if *censored {
                area.draw(&Circle::new(p, 6, style.color.stroke_width(2)))
                    .map_err(e)?;
            } else {
                area.draw(&Circle::new(p, 4, style.color.filled()))
                    .map_err(e)?;
            }
        }
    }
    Ok(())
}

/// Writes the envelope report of `folder` into `DIR/report`.
pub fn envelope_report(folder: &StudyFolder, dir: &Path) -> Result<ReportOutput, StudyError> {
    let study = &folder.study;
    let spec = study
        .spec
        .push_envelope
        .as_ref()
        .expect("an envelope study");
    let path = dir.join(ENVELOPE_FILE);
    let text = read_text_capped(&path, MAX_TABLE_BYTES, Links::Refuse).map_err(|why| {
        StudyError::Report {
            what: path.display().to_string(),
            message: format!("{why}; run `pacc-runner sweep` on the study first"),
        }
    })?;
    let rows = parse_envelope_csv(&text, &path.display().to_string())?;
    let _lock =
        pacc_sim::output::FolderLock::report(dir).map_err(crate::study::folder::lock_error)?;
    let out = inside(dir, Path::new("report"), true)?;
    let mut arms: Vec<String> = Vec::new();
    let mut groups: Vec<(String, f64, String)> = Vec::new();
    for r in &rows {
        if !arms.contains(&r.arm) {
            arms.push(r.arm.clone());
        }
        let g = (r.gait.clone(), r.payload_kg, r.controller.clone());
        if !groups.contains(&g) {
            groups.push(g);
        }
    }
    let palette = d_ud_styles();
    let series: Vec<SeriesStyle> = arms
        .iter()
        .enumerate()
        .map(|(i, a)| SeriesStyle {
            label: match a.as_str() {
                "D" => palette[0].label.clone(),
                "UD" => palette[1].label.clone(),
                _ => a.clone(),
            },
            color: match a.as_str() {
                "D" => palette[0].color,
                "UD" => palette[1].color,
                _ => {
                    let (r, g, b) = Palette99::pick(i + 2).to_rgba().rgb();
                    RGBColor(r, g, b)
                }
            },
        })
        .collect();
    let panels: Vec<PolarPanel> = groups
        .iter()
        .map(|(gait, payload_kg, controller)| PolarPanel {
            title: format!("{gait}, {payload_kg} kg, {controller}"),
            curves: arms
                .iter()
                .map(|arm| {
                    rows.iter()
                        .filter(|r| {
                            &r.gait == gait
                                && r.payload_kg == *payload_kg
                                && &r.controller == controller
                                && &r.arm == arm
                        })
                        .map(|r| (r.direction_deg, r.survived_n, r.failed_n.is_none()))
                        .collect()
                })
                .collect(),
        })
        .collect();
    let figure = PolarFigure {
        title: format!(
            "Largest push survived, N ({} s at t = {} s; seen from above, ahead up)",
            spec.duration_s, spec.start_s
        ),
        key: format!(
            "dot: bracketed to {} N; ring: {} N survived",
            spec.resolution_n, spec.max_force_n
        ),
        series,
        panels,
        max_n: spec.max_force_n,
    };
    let mut files = Vec::new();
    files.extend(render(&figure, &out, "push_envelope")?);
    let mut md = String::new();
    let _ = writeln!(md, "# Push-recovery envelope: {}\n", study.spec.name);
    let _ = writeln!(
        md,
        "Each condition walks and is pushed at t = {} s for {} s, in {} directions counter-clockwise \
         from straight ahead (90 deg: to the left). The largest force it survives is found by \
         bisection to {} N, up to {} N. A probe survives when its run completes; the summaries \
         of every probe are in `runs/`.\n",
        spec.start_s, spec.duration_s, spec.directions, spec.resolution_n, spec.max_force_n
    );
    let _ = writeln!(md, "![push envelope](push_envelope.svg)\n");
    let _ = writeln!(
        md,
        "| gait | payload (kg) | arm | controller | direction (deg) | survived (N) | failed at (N) | impulse survived (N s) |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|");
    let mut incomplete = Vec::new();
    for r in &rows {
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {:.2} |",
            r.gait,
            r.payload_kg,
            r.arm,
            r.controller,
            r.direction_deg,
            r.survived_n,
            r.failed_n
                .map_or(format!("> {}", spec.max_force_n), |f| f.to_string()),
            r.survived_n * spec.duration_s
        );
        if !r.complete {
            incomplete.push((
                format!(
                    "{}_{}kg_{}_{} at {} deg",
                    r.gait, r.payload_kg, r.arm, r.controller, r.direction_deg
                ),
                "bisection incomplete".to_string(),
            ));
        }
    }
    let md_path = out.join("report.md");
    write_atomic(&md_path, &md)?;
    files.push(md_path);
    Ok(ReportOutput {
        dir: out,
        files,
        completed: rows.len() - incomplete.len(),
        not_completed: incomplete,
        time_series_missing: None,
        presets_missing: None,
        unreadable: Vec::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_reads_back_and_names_a_bad_line() {
        let text = "gait,payload_kg,arm,controller,direction_deg,survived_force_n,failed_force_n,\
                    survived_impulse_ns,failed_outcome,probes,complete\n\
                    cdc,2,D,pacc,0,187.5,193.8,18.75,fell,7,true\n\
                    cdc,2,UD,pacc,45,400,,40,,1,true\n";
        let rows = parse_envelope_csv(text, "envelope.csv").unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0].failed_n, Some(193.8));
        assert_eq!(rows[1].failed_n, None);
        assert!(rows[1].complete);
        let err = parse_envelope_csv(&text.replace("187.5", "x"), "envelope.csv").unwrap_err();
        assert!(err.to_string().contains("line 2"), "{err}");
    }
}
