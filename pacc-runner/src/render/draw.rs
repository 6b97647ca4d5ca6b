//! One frame of a run drawn with plotters: a header (run, time, ZMP margin), a side view
//! (x_w, z_w: the robot seen from its right, walking to the right) and a top view (x_w, y_w)
//! that follow the trunk, the support polygon, the ZMP and the hook force over the robot, and a
//! key. The same code draws the video's frames (into an RGB buffer) and the stills (PNG).
//!
//! Both views keep one scale on both axes (metres per pixel), fixed for a whole video: the
//! camera moves with the trunk, the ground's grid lines stay put, so the robot is seen walking.

use super::log::RunLog;
use pacc_metrics::support::convex_hull_ccw;
use pacc_sim::log::FORCE_ARROW_M_PER_N;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

const FONT: &str = "sans-serif";
/// Support polygon (the log's 3D-view colour).
const SUPPORT: RGBColor = RGBColor(26, 115, 242);
/// ZMP.
const ZMP: RGBColor = RGBColor(220, 20, 20);
/// Hook force arrow.
const FORCE: RGBColor = RGBColor(160, 0, 170);
/// An event's push on the trunk.
const PUSH: RGBColor = RGBColor(0, 150, 140);
/// Scale of the push arrow in both views, m per N (a 100 N push: 0.2 m).
pub const PUSH_M_PER_N: f64 = 0.002;
const GROUND: RGBColor = RGBColor(90, 90, 90);
const GRID: RGBColor = RGBColor(225, 225, 225);
const INK: RGBColor = RGBColor(20, 20, 20);
const MUTED: RGBColor = RGBColor(100, 100, 100);
/// Margin colours: near the boundary (< [`NEAR_BOUNDARY_M`]) and outside (< 0).
const NEAR: RGBColor = RGBColor(215, 120, 0);
/// Margin colour away from the boundary.
const SAFE: RGBColor = RGBColor(0, 130, 60);
/// The study's near-boundary threshold of the ZMP margin (m).
pub const NEAR_BOUNDARY_M: f64 = 0.04;

/// Length of the hook force arrow per newton in the side view (m/N): the log's 3D-view scale.
pub const SIDE_FORCE_M_PER_N: f64 = FORCE_ARROW_M_PER_N;
/// Length of the arrow of the hook force's horizontal part per newton in the top view (m/N):
/// larger than the side view's, the horizontal force being a few newtons.
pub const TOP_FORCE_M_PER_N: f64 = 0.05;

use crate::study::report::{DrawError, DrawResult};

fn e<T: std::fmt::Display>(x: T) -> DrawError {
    DrawError::new(x)
}

/// What a view must show around the trunk, fixed for a whole video: x and y relative to the
/// trunk, z absolute (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Extent {
    /// x_w range relative to the trunk (m).
    pub dx_m: (f64, f64),
    /// y_w range relative to the trunk (m).
    pub dy_m: (f64, f64),
    /// z_w range (m).
    pub z_m: (f64, f64),
}

impl Extent {
    /// The box around every drawn point of `log` at `times_s` (relative to the trunk in x and
    /// y), the ground and a margin.
    pub fn of_run(log: &RunLog, times_s: &[f64]) -> Extent {
        let (mut dx, mut dy, mut z) = ((0.0f64, 0.0f64), (0.0f64, 0.0f64), (0.0f64, 0.0f64));
        for &t in times_s {
            let frames = log.frames_w(t);
            let trunk = log.trunk_w_m(&frames);
            for p in log.solid_points_w(&frames).iter().flatten() {
                if p.iter().all(|v| v.is_finite()) {
                    dx = (dx.0.min(p[0] - trunk[0]), dx.1.max(p[0] - trunk[0]));
                    dy = (dy.0.min(p[1] - trunk[1]), dy.1.max(p[1] - trunk[1]));
                    z = (z.0.min(p[2]), z.1.max(p[2]));
                }
            }
        }
        let pad = 0.12;
        Extent {
            dx_m: (dx.0 - pad, dx.1 + pad),
            dy_m: (dy.0 - pad, dy.1 + pad),
            z_m: (z.0 - 0.06, z.1 + pad),
        }
    }

    /// The box holding both.
    pub fn union(&self, other: &Extent) -> Extent {
        let u = |a: (f64, f64), b: (f64, f64)| (a.0.min(b.0), a.1.max(b.1));
        Extent {
            dx_m: u(self.dx_m, other.dx_m),
            dy_m: u(self.dy_m, other.dy_m),
            z_m: u(self.z_m, other.z_m),
        }
    }
}

/// Text sizes (pixels) for a frame `height_px` tall.
fn font_px(height_px: u32) -> u32 {
    (height_px / 34).clamp(10, 40)
}

fn text(size_px: u32, color: &RGBColor, pos: Pos) -> TextStyle<'_> {
    TextStyle::from((FONT, size_px).into_font())
        .color(color)
        .pos(pos)
}

/// Pixel width of `s` in the text style `style`.
fn width_px<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, s: &str, style: &TextStyle) -> i32 {
    area.estimate_text_size(s, style)
        .map_or(0, |(w, _)| w as i32)
}

/// The ZMP margin as printed, and its colour.
fn margin_text(margin_m: Option<f64>) -> (String, &'static RGBColor) {
    match margin_m {
        Some(m) if m.is_finite() => (
            format!("{m:+.3} m"),
            if m < 0.0 {
                &ZMP
            } else if m < NEAR_BOUNDARY_M {
                &NEAR
            } else {
                &SAFE
            },
        ),
        _ => ("n/a (support not a polygon)".into(), &MUTED),
    }
}

/// Draws the run `log` at `t_s` into `area` (a whole frame but its key, or half of it beside
/// another run), with `extent` the views' fixed extent and `f` the text size (pixels).
pub fn draw_run<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    log: &RunLog,
    t_s: f64,
    extent: &Extent,
    f: u32,
) -> DrawResult {
    let header_h = (f as f64 * 2.7) as u32;
    let (header, body) = area.split_vertically(header_h);
    draw_header(&header, log, t_s, f)?;
    let (bw, bh) = body.dim_in_pixel();
    let (side, top) = if bw as f64 >= 1.6 * bh as f64 {
        body.split_horizontally(bw / 2)
    } else {
        body.split_vertically(bh / 2)
    };
    let frames = log.frames_w(t_s);
    let trunk = log.trunk_w_m(&frames);
    let points = log.solid_points_w(&frames);
    draw_view(&side, log, t_s, extent, trunk, &points, View::Side, f)?;
    draw_view(&top, log, t_s, extent, trunk, &points, View::Top, f)
}

fn draw_header<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    log: &RunLog,
    t_s: f64,
    f: u32,
) -> DrawResult {
    let pad = (f / 2) as i32;
    let big = (f as f64 * 1.15) as u32;
    let left = Pos::new(HPos::Left, VPos::Top);
    let name_style = text(big, &INK, left);
    area.draw(&Text::new(
        log.name.clone(),
        (pad, pad / 2),
        name_style.clone(),
    ))
    .map_err(e)?;
    if !log.description.is_empty() {
        let x = pad + width_px(area, &log.name, &name_style) + 2 * pad;
        area.draw(&Text::new(
            log.description.clone(),
            (x, pad / 2 + (big - f) as i32),
            text(f, &MUTED, left),
        ))
        .map_err(e)?;
    }
    let y = pad / 2 + (f as f64 * 1.45) as i32;
    let time = format!("t = {t_s:.2} s");
    let style = text(f, &INK, left);
    area.draw(&Text::new(time.clone(), (pad, y), style.clone()))
        .map_err(e)?;
    // Placed for the widest time of the run, so that the margin does not move.
    let x =
        pad + width_px(
            area,
            &format!("t = {:.2} s", log.range_s.1.max(10.0)),
            &style,
        ) + 2 * pad;
    let label = "ZMP margin ";
    area.draw(&Text::new(label, (x, y), style.clone()))
        .map_err(e)?;
    let (m, color) = margin_text(log.zmp_at(t_s).and_then(|z| z.zmp_margin_m));
    area.draw(&Text::new(
        m,
        (x + width_px(area, label, &style), y),
        text(f, color, left),
    ))
    .map_err(e)
}

/// The key: each overlay named in its colour.
fn draw_key<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, f: u32) -> DrawResult {
    let size = (f as f64 * 0.85) as u32;
    let pad = (f / 2) as i32;
    let left = Pos::new(HPos::Left, VPos::Center);
    let y = (area.dim_in_pixel().1 / 2) as i32;
    let force_key = format!(
        "hook force (side {} cm/N, top {} cm/N)",
        SIDE_FORCE_M_PER_N * 100.0,
        TOP_FORCE_M_PER_N * 100.0
    );
    let items = [
        ("support polygon", &SUPPORT),
        ("ZMP", &ZMP),
        (force_key.as_str(), &FORCE),
        ("margin < 0.04 m", &NEAR),
        ("push (0.2 cm/N)", &PUSH),
    ];
    let mut x = pad;
    for (label, color) in items {
        let style = text(size, color, left);
        area.draw(&Text::new(label, (x, y), style.clone()))
            .map_err(e)?;
        x += width_px(area, label, &style) + 2 * pad;
    }
    Ok(())
}

#[derive(Clone, Copy, PartialEq)]
enum View {
    /// x_w right, z_w up, seen from -y (the robot's right side).
    Side,
    /// x_w right, y_w up, seen from above.
    Top,
}

impl View {
    /// Screen axes: indices into a world point.
    fn axes(self) -> (usize, usize) {
        match self {
            View::Side => (0, 2),
            View::Top => (0, 1),
        }
    }

    /// Depth towards the viewer (larger: nearer, drawn later).
    fn nearness(self, p: &[f64; 3]) -> f64 {
        match self {
            View::Side => -p[1],
            View::Top => p[2],
        }
    }
}

type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

#[allow(clippy::too_many_arguments)]
fn draw_view<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    log: &RunLog,
    t_s: f64,
    extent: &Extent,
    trunk: [f64; 3],
    points: &[Vec<[f64; 3]>],
    view: View,
    f: u32,
) -> DrawResult {
    let label = (f as f64 * 0.8) as u32;
    let build = |x: std::ops::Range<f64>, y: std::ops::Range<f64>| {
        ChartBuilder::on(area)
            .margin((f / 2).max(3))
            .margin_right(f)
            .x_label_area_size((label as f64 * 3.0) as u32)
            .y_label_area_size((label as f64 * 4.2) as u32)
            .build_cartesian_2d(x, y)
    };
    // The plotting area's size in pixels, then one scale on both axes.
    let (pw, ph) = build(0.0..1.0, 0.0..1.0)
        .map_err(e)?
        .plotting_area()
        .dim_in_pixel();
    let (xr, yr) = match view {
        View::Side => (
            (trunk[0] + extent.dx_m.0, trunk[0] + extent.dx_m.1),
            extent.z_m,
        ),
        View::Top => (
            (trunk[0] + extent.dx_m.0, trunk[0] + extent.dx_m.1),
            (trunk[1] + extent.dy_m.0, trunk[1] + extent.dy_m.1),
        ),
    };
    let m_per_px = ((xr.1 - xr.0) / pw.max(1) as f64).max((yr.1 - yr.0) / ph.max(1) as f64);
    let span = |r: (f64, f64), px: u32| {
        let c = 0.5 * (r.0 + r.1);
        let half = 0.5 * m_per_px * px as f64;
        (c - half)..(c + half)
    };
    // The side view keeps the ground at the bottom; spare height goes above the robot.
    let y = match view {
        View::Side => yr.0..(yr.0 + m_per_px * ph as f64),
        View::Top => span(yr, ph),
    };
    let mut chart = build(span(xr, pw), y).map_err(e)?;
    let y_name = match view {
        View::Side => "z_w (m)",
        View::Top => "y_w (m)",
    };
    chart
        .configure_mesh()
        .x_desc("x_w (m)")
        .y_desc(y_name)
        .x_labels(((pw as f64 * m_per_px) / 0.2).ceil() as usize + 1)
        .y_labels(((ph as f64 * m_per_px) / 0.2).ceil() as usize + 1)
        // `+ 0.0` prints -0.0 as 0.0.
        .x_label_formatter(&|v| format!("{:.1}", v + 0.0))
        .y_label_formatter(&|v| format!("{:.1}", v + 0.0))
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
        .label_style((FONT, label))
        .axis_desc_style((FONT, label))
        .draw()
        .map_err(e)?;
    let (a, b) = view.axes();
    let zmp = log.zmp_at(t_s);
    let polygon: Vec<(f64, f64)> = zmp.map_or(Vec::new(), |z| {
        z.support_polygon_w_m.iter().map(|p| (p[0], p[1])).collect()
    });
    // Under the robot: the ground (side) or the support polygon's area (top).
    match view {
        View::Side => {
            let x = chart.x_range();
            chart
                .draw_series([PathElement::new(
                    vec![(x.start, 0.0), (x.end, 0.0)],
                    GROUND.stroke_width(2),
                )])
                .map_err(e)?;
        }
        View::Top => {
            if polygon.len() >= 3 {
                chart
                    .draw_series([Polygon::new(polygon.clone(), SUPPORT.mix(0.18).filled())])
                    .map_err(e)?;
            }
        }
    }
    draw_robot(&mut chart, log, points, view)?;
    // Over the robot: the support polygon, the ZMP and the hook force.
    let px = |n: f64| n * m_per_px;
    match view {
        View::Side => {
            if let Some((lo, hi)) =
                polygon
                    .iter()
                    .map(|p| p.0)
                    .fold(None, |acc: Option<(f64, f64)>, x| {
                        Some(acc.map_or((x, x), |(l, h)| (l.min(x), h.max(x))))
                    })
            {
                chart
                    .draw_series([PathElement::new(
                        vec![(lo, 0.0), (hi, 0.0)],
                        SUPPORT.stroke_width((f / 4).max(3)),
                    )])
                    .map_err(e)?;
            }
        }
        View::Top => {
            if polygon.len() >= 2 {
                let mut closed = polygon.clone();
                closed.push(polygon[0]);
                chart
                    .draw_series([PathElement::new(closed, SUPPORT.stroke_width(2))])
                    .map_err(e)?;
            }
        }
    }
    if let Some(p) = zmp.and_then(|z| z.zmp_w_m) {
        let at = match view {
            View::Side => (p[0], 0.0),
            View::Top => (p[0], p[1]),
        };
        let r = (f as f64 * 0.35).max(3.0) as i32;
        chart
            .draw_series([
                Circle::new(at, r + 1, WHITE.filled()),
                Circle::new(at, r, ZMP.filled()),
            ])
            .map_err(e)?;
    }
    let hook = log.hook_at(t_s);
    let scale = match view {
        View::Side => SIDE_FORCE_M_PER_N,
        View::Top => TOP_FORCE_M_PER_N,
    };
    let tail = (hook.hook_pos_w_m[a], hook.hook_pos_w_m[b]);
    let d = (
        hook.hook_force_w_n[a] * scale,
        hook.hook_force_w_n[b] * scale,
    );
    draw_arrow(
        &mut chart,
        tail,
        d,
        px(f as f64 * 0.6),
        (f / 6).max(2),
        &FORCE,
    )?;
    // An event's push, its head on the trunk's origin.
    let push = log.push_at(t_s);
    if push.iter().any(|p| *p != 0.0) {
        let d = (push[a] * PUSH_M_PER_N, push[b] * PUSH_M_PER_N);
        let tail = (trunk[a] - d.0, trunk[b] - d.1);
        draw_arrow(
            &mut chart,
            tail,
            d,
            px(f as f64 * 0.8),
            (f / 4).max(2),
            &PUSH,
        )?;
    }
    // The view's name in its top-left corner.
    let name = match view {
        View::Side => "side (from the right)",
        View::Top => "top",
    };
    let corner = chart.backend_coord(&(chart.x_range().start, chart.y_range().end));
    let base = area.get_base_pixel();
    area.draw(&Text::new(
        name,
        (corner.0 - base.0 + 4, corner.1 - base.1 + 3),
        text(label, &MUTED, Pos::new(HPos::Left, VPos::Top)),
    ))
    .map_err(e)
}

/// The robot's solids as the convex hulls of their projected points, far ones first, each
/// filled with its colour and outlined a little darker.
fn draw_robot<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    log: &RunLog,
    points: &[Vec<[f64; 3]>],
    view: View,
) -> DrawResult {
    let (a, b) = view.axes();
    let mut order: Vec<(f64, usize)> = points
        .iter()
        .enumerate()
        .filter(|(_, p)| !p.is_empty())
        .map(|(i, p)| {
            let n = p.iter().map(|q| view.nearness(q)).sum::<f64>() / p.len() as f64;
            (n, i)
        })
        .collect();
    order.sort_by(|x, y| x.0.total_cmp(&y.0));
    for (_, i) in order {
        let projected: Vec<[f64; 2]> = points[i]
            .iter()
            .filter(|p| p.iter().all(|v| v.is_finite()))
            .map(|p| [p[a], p[b]])
            .collect();
        let hull: Vec<(f64, f64)> = convex_hull_ccw(&projected)
            .into_iter()
            .map(|[x, y]| (x, y))
            .collect();
        if hull.len() < 3 {
            continue;
        }
        let [r, g, bl] = log.solids[i].rgb;
        let fill = RGBColor(r, g, bl);
        let dark = RGBColor(
            (r as f64 * 0.6) as u8,
            (g as f64 * 0.6) as u8,
            (bl as f64 * 0.6) as u8,
        );
        let mut outline = hull.clone();
        outline.push(hull[0]);
        chart
            .draw_series([Polygon::new(hull, fill.filled())])
            .map_err(e)?;
        chart
            .draw_series([PathElement::new(outline, dark.stroke_width(1))])
            .map_err(e)?;
    }
    Ok(())
}

/// An arrow from `tail` along `d` (world metres) in `color`, its head `head_m` long; nothing for a
/// non-finite or negligible vector.
fn draw_arrow<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    tail: (f64, f64),
    d: (f64, f64),
    head_m: f64,
    width_px: u32,
    color: &RGBColor,
) -> DrawResult {
    let len = d.0.hypot(d.1);
    if !(len.is_finite() && tail.0.is_finite() && tail.1.is_finite()) || len < 0.25 * head_m {
        return Ok(());
    }
    let u = (d.0 / len, d.1 / len);
    let tip = (tail.0 + d.0, tail.1 + d.1);
    let head = head_m.min(0.6 * len);
    let base = (tip.0 - u.0 * head, tip.1 - u.1 * head);
    let half = 0.5 * head;
    let wing = |s: f64| (base.0 - s * u.1 * half, base.1 + s * u.0 * half);
    chart
        .draw_series([PathElement::new(
            vec![tail, base],
            color.stroke_width(width_px),
        )])
        .map_err(e)?;
    chart
        .draw_series([Polygon::new(
            vec![tip, wing(1.0), wing(-1.0)],
            color.filled(),
        )])
        .map_err(e)?;
    Ok(())
}

/// Draws one frame: the runs side by side (one or two), each in its own panel, at `t_s`, and
/// the key across the bottom.
pub fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    runs: &[&RunLog],
    t_s: f64,
    extent: &Extent,
) -> DrawResult {
    root.fill(&WHITE).map_err(e)?;
    let (w, h) = root.dim_in_pixel();
    let f = font_px(h);
    let key_h = (f as f64 * 1.7) as u32;
    let (body, key) = root.split_vertically(h.saturating_sub(key_h));
    let n = runs.len().max(1) as u32;
    let panels = body.split_evenly((1, n as usize));
    for (panel, log) in panels.iter().zip(runs) {
        draw_run(panel, log, t_s, extent, f)?;
    }
    for k in 1..n {
        let x = (k * w / n) as i32;
        root.draw(&PathElement::new(
            vec![(x, 0), (x, h.saturating_sub(key_h) as i32)],
            GROUND.stroke_width(2),
        ))
        .map_err(e)?;
    }
    draw_key(&key, f)
}
