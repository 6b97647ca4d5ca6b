//! SVG text as outlines: every `<text>` element that plotters writes is replaced by a `<path>`
//! of the glyph outlines of the figures' TrueType font, laid out as the PNG lays it out, so that
//! an SVG looks the same in every viewer (no font is needed to display it, none is embedded).

use ab_glyph::{Font, FontRef, GlyphId, OutlineCurve, Point};
use std::fmt::Write as _;

/// plotters writes `font-size` as the pixel size divided by this factor.
const PLOTTERS_SIZE_FACTOR: f64 = 1.24;

/// `svg` with each `<text ...>content</text>` replaced by an outlined `<path>`.
pub fn outline_texts(svg: &str, font: &FontRef<'_>) -> String {
    let mut out = String::with_capacity(svg.len() * 3);
    let mut rest = svg;
    while let Some(start) = rest.find("<text") {
        out.push_str(&rest[..start]);
        let element = &rest[start..];
        let (Some(tag_end), Some(close)) = (element.find('>'), element.find("</text>")) else {
            break;
        };
        let tag = &element[..tag_end];
        let content = unescape(element[tag_end + 1..close].trim());
        out.push_str(&text_path(tag, &content, font));
        rest = &element[close + "</text>".len()..];
    }
    out.push_str(rest);
    out
}

/// The value of attribute `name` in the opening tag `tag`.
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let i = tag.find(&key)? + key.len();
    let j = tag[i..].find('"')?;
    Some(&tag[i..i + j])
}

fn unescape(text: &str) -> String {
    text.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

fn number(tag: &str, name: &str) -> f64 {
    attr(tag, name).and_then(|v| v.parse().ok()).unwrap_or(0.0)
}

/// One text element as a path (same position, anchor, baseline shift, colour, rotation).
fn text_path(tag: &str, content: &str, font: &FontRef<'_>) -> String {
    let px_height = number(tag, "font-size") * PLOTTERS_SIZE_FACTOR;
    let scale = px_height as f32 / font.height_unscaled();
    let glyphs: Vec<GlyphId> = content.chars().map(|c| font.glyph_id(c)).collect();
    let mut pens = Vec::with_capacity(glyphs.len());
    let mut pen = 0.0f32;
    for (k, g) in glyphs.iter().enumerate() {
        if k > 0 {
            pen += font.kern_unscaled(glyphs[k - 1], *g);
        }
        pens.push(pen);
        pen += font.h_advance_unscaled(*g);
    }
    let width = pen * scale;
    let x = number(tag, "x") as f32;
    let y = number(tag, "y") as f32;
    let x0 = match attr(tag, "text-anchor") {
        Some("middle") => x - 0.5 * width,
        Some("end") => x - width,
        _ => x,
    };
    let em = font.units_per_em().unwrap_or(1000.0) * scale;
    // Vertical centring on the capital height, as the bitmap backend centres its text.
    let cap_height = font
        .outline(font.glyph_id('H'))
        // (ab_glyph's outline bounds may list the larger y as `min`.)
        .map_or(0.7 * em, |o| {
            (o.bounds.max.y - o.bounds.min.y).abs() * scale
        });
    let baseline = y + match attr(tag, "dy") {
        Some("0.76em") => 0.76 * em,
        Some("0.5ex") => 0.5 * cap_height,
        Some("-0.5ex") => -0.5 * cap_height,
        _ => 0.0,
    };
    let mut d = String::new();
    for (g, pen) in glyphs.iter().zip(&pens) {
        let Some(outline) = font.outline(*g) else {
            continue;
        };
        let at = |p: Point| (x0 + (pen + p.x) * scale, baseline - p.y * scale);
        let mut current: Option<Point> = None;
        for curve in &outline.curves {
            let (start, end) = match curve {
                OutlineCurve::Line(a, b) => (*a, *b),
                OutlineCurve::Quad(a, _, b) => (*a, *b),
                OutlineCurve::Cubic(a, _, _, b) => (*a, *b),
            };
            if current != Some(start) {
                if current.is_some() {
                    d.push('Z');
                }
                let (sx, sy) = at(start);
                let _ = write!(d, "M{sx:.2} {sy:.2}");
            }
            match curve {
                OutlineCurve::Line(_, b) => {
                    let (bx, by) = at(*b);
                    let _ = write!(d, "L{bx:.2} {by:.2}");
                }
                OutlineCurve::Quad(_, c, b) => {
                    let ((cx, cy), (bx, by)) = (at(*c), at(*b));
                    let _ = write!(d, "Q{cx:.2} {cy:.2} {bx:.2} {by:.2}");
                }
                OutlineCurve::Cubic(_, c1, c2, b) => {
                    let ((ax, ay), (cx, cy), (bx, by)) = (at(*c1), at(*c2), at(*b));
                    let _ = write!(d, "C{ax:.2} {ay:.2} {cx:.2} {cy:.2} {bx:.2} {by:.2}");
                }
            }
            current = Some(end);
        }
        if current.is_some() {
            d.push('Z');
        }
    }
    let mut path = format!(
        "<path d=\"{d}\" fill=\"{}\" opacity=\"{}\"",
        attr(tag, "fill").unwrap_or("#000000"),
        attr(tag, "opacity").unwrap_or("1")
    );
    if let Some(t) = attr(tag, "transform") {
        let _ = write!(path, " transform=\"{t}\"");
    }
    // The text itself stays searchable and accessible.
    let _ = write!(path, "><title>{}</title></path>", escape(content));
    path
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_text_becomes_an_anchored_path() {
        let Ok(path) = super::super::font::font_path() else {
            return; // no font on this machine: `report` itself refuses to run then
        };
        let bytes = std::fs::read(path).unwrap();
        let font = FontRef::try_from_slice(&bytes).unwrap();
        let svg = "<svg>\n<text x=\"100\" y=\"50\" dy=\"0.5ex\" text-anchor=\"end\" \
                   font-family=\"sans-serif\" font-size=\"12\" opacity=\"1\" fill=\"#FF0000\" \
                   transform=\"rotate(270, 100, 50)\">\nA &lt; b\n</text>\n</svg>\n";
        let out = outline_texts(svg, &font);
        assert!(!out.contains("<text"), "{out}");
        assert!(out.contains("fill=\"#FF0000\""), "{out}");
        assert!(out.contains("transform=\"rotate(270, 100, 50)\""), "{out}");
        assert!(out.contains("<title>A &lt; b</title>"), "{out}");
        // Right-anchored at x = 100: every point left of it.
        let d = attr(&out, "d").unwrap();
        let xs: Vec<f64> = d
            .split(|c: char| c.is_ascii_alphabetic())
            .filter(|s| !s.is_empty())
            .flat_map(|s| s.split(' ').step_by(2).map(|x| x.parse::<f64>().unwrap()))
            .collect();
        assert!(xs.iter().all(|x| *x <= 100.5), "{xs:?}");
        assert!(xs.iter().any(|x| *x < 80.0), "{xs:?}");
        assert!(out.starts_with("<svg>\n<path") && out.ends_with("</path>\n</svg>\n"));
    }
}

#[cfg(test)]
mod centring {
    use super::*;

    /// The y range of the points of a path.
    fn y_range(d: &str) -> (f64, f64) {
        let numbers: Vec<f64> = d
            .split(|c: char| c.is_ascii_alphabetic() || c == ' ')
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().unwrap())
            .collect();
        numbers
            .iter()
            .skip(1)
            .step_by(2)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), y| {
                (lo.min(*y), hi.max(*y))
            })
    }

    #[test]
    fn centred_text_is_centred_on_its_y_and_top_text_hangs_below_it() {
        let Ok(path) = super::super::font::font_path() else {
            return;
        };
        let bytes = std::fs::read(path).unwrap();
        let font = FontRef::try_from_slice(&bytes).unwrap();
        let tag = |dy: &str| {
            format!("<text x=\"10\" y=\"100\" dy=\"{dy}\" text-anchor=\"start\" font-size=\"20\"")
        };
        let centre = text_path(&tag("0.5ex"), "H", &font);
        let (lo, hi) = y_range(attr(&centre, "d").unwrap());
        assert!(((lo + hi) / 2.0 - 100.0).abs() < 1.0, "{lo} {hi}");
        let top = text_path(&tag("0.76em"), "H", &font);
        let (lo, _) = y_range(attr(&top, "d").unwrap());
        assert!(lo > 100.0 && lo < 106.0, "{lo}");
    }
}
