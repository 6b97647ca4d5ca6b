//! The machinery of the one declaration of a step's quantities: [`step_record!`] turns a list
//! of channels and their fields into the [`crate::step::StepRecord`] struct, the JSON message of
//! each channel (borrowed from the record) and its JSON Schema (each property described by the
//! field's doc comment). Adding a logged quantity is one field in `step.rs`.
//!
//! A field's schema follows from its Rust type ([`FieldSchema`]); numbers are nullable because
//! non-finite values (a diverging run) are written as `null`.

use serde::ser::{Serialize, SerializeSeq, Serializer};
use serde_json::{json, Map, Value};

use pacc_metrics::SupportKind;

/// The JSON Schema of a logged field of this type, with its description.
pub trait FieldSchema {
    /// The schema of a field described by `description`.
    fn schema(description: &str) -> Value;
}

/// A nullable number.
fn number() -> Value {
    json!({ "type": ["number", "null"] })
}

fn fixed(len: usize, items: Value) -> Value {
    json!({ "type": "array", "items": items, "minItems": len, "maxItems": len })
}

fn described(mut schema: Value, description: &str) -> Value {
    schema["description"] = Value::from(description);
    schema
}

/// The schema of a value without its description (the items of arrays).
trait ItemSchema {
    fn item() -> Value;
}

impl ItemSchema for f64 {
    fn item() -> Value {
        number()
    }
}

impl ItemSchema for bool {
    fn item() -> Value {
        json!({ "type": "boolean" })
    }
}

impl<T: ItemSchema, const N: usize> ItemSchema for [T; N] {
    fn item() -> Value {
        fixed(N, T::item())
    }
}

impl<T: ItemSchema> FieldSchema for T {
    fn schema(description: &str) -> Value {
        described(T::item(), description)
    }
}

impl<const N: usize> FieldSchema for Option<[f64; N]> {
    fn schema(description: &str) -> Value {
        json!({ "anyOf": [fixed(N, number()), { "type": "null" }], "description": description })
    }
}

impl FieldSchema for Option<f64> {
    fn schema(description: &str) -> Value {
        described(number(), description)
    }
}

impl FieldSchema for u32 {
    fn schema(description: &str) -> Value {
        json!({ "type": "integer", "minimum": 0, "description": description })
    }
}

impl FieldSchema for u64 {
    fn schema(description: &str) -> Value {
        u32::schema(description)
    }
}

impl FieldSchema for &'static str {
    fn schema(description: &str) -> Value {
        json!({ "type": "string", "description": description })
    }
}

/// The support region's shape, written as its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SupportShape(pub SupportKind);

impl Serialize for SupportShape {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.0.as_str())
    }
}

impl FieldSchema for SupportShape {
    fn schema(description: &str) -> Value {
        let names: Vec<&str> = [
            SupportKind::None,
            SupportKind::Point,
            SupportKind::Line,
            SupportKind::Polygon,
        ]
        .iter()
        .map(|k| k.as_str())
        .collect();
        json!({ "enum": names, "description": description })
    }
}

/// Maximum number of vertices of the support polygon (one per stance foot).
pub const MAX_SUPPORT_POINTS: usize = 4;

/// The support polygon's vertices on the ground, world frame (m): the first `count` of
/// `points_w_m` (at most [`MAX_SUPPORT_POINTS`]); written as the list of those vertices.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SupportPolygon {
    /// Vertex storage; entries from `count` on are ignored.
    pub points_w_m: [[f64; 2]; MAX_SUPPORT_POINTS],
    /// Number of valid vertices (0..=4; the logger refuses a frame with more).
    pub count: usize,
}

impl SupportPolygon {
    /// The polygon of `points` (the first [`MAX_SUPPORT_POINTS`] of them).
    ///
    /// ```
    /// use pacc_sim::log::SupportPolygon;
    /// let p = SupportPolygon::new(&[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
    /// assert_eq!(p.points().len(), 3);
    /// ```
    pub fn new(points: &[[f64; 2]]) -> Self {
        let count = points.len().min(MAX_SUPPORT_POINTS);
        let mut points_w_m = [[0.0; 2]; MAX_SUPPORT_POINTS];
        points_w_m[..count].copy_from_slice(&points[..count]);
        Self { points_w_m, count }
    }

    /// The valid vertices.
    pub fn points(&self) -> &[[f64; 2]] {
        &self.points_w_m[..self.count.min(MAX_SUPPORT_POINTS)]
    }
}

impl Serialize for SupportPolygon {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let points = self.points();
        let mut seq = serializer.serialize_seq(Some(points.len()))?;
        for p in points {
            seq.serialize_element(p)?;
        }
        seq.end()
    }
}

impl FieldSchema for SupportPolygon {
    fn schema(description: &str) -> Value {
        json!({
            "type": "array",
            "items": fixed(2, number()),
            "maxItems": MAX_SUPPORT_POINTS,
            "description": description,
        })
    }
}

/// A doc comment's lines as one sentence (the leading spaces of `///` lines removed).
pub fn doc_text(lines: &[&str]) -> String {
    lines
        .iter()
        .map(|l| l.trim())
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(" ")
}

/// An object schema with `time_s` and `properties`, all required.
pub fn object_schema(title: &str, description: &str, properties: Vec<(&str, Value)>) -> Value {
    let mut props = Map::new();
    props.insert(
        "time_s".into(),
        json!({ "type": "number", "description": "Simulation time (s)" }),
    );
    for (name, schema) in properties {
        props.insert(name.into(), schema);
    }
    let required: Vec<Value> = props.keys().map(|k| Value::from(k.as_str())).collect();
    json!({
        "title": title,
        "description": description,
        "type": "object",
        "properties": props,
        "required": required,
    })
}

/// Declares the step record: its plain fields, then one block per JSON channel of the log with
/// the fields stored in the record and, after `derived`, fields computed from the record when the
/// message is written. It generates `StepRecord` (every stored field), a message struct per channel
/// (`time_s` plus the channel's fields, borrowed) and `json_schema_of(Topic)`.
macro_rules! step_record {
    (
        $(#[doc = $frame_doc:literal])*
        plain {
            $( $(#[doc = $pdoc:literal])* $pfield:ident : $pty:ty = $pdefault:expr ),* $(,)?
        }
        $(
            $(#[doc = $cdoc:literal])*
            channel $topic:ident $message:ident {
                $( $(#[doc = $doc:literal])* $field:ident : $ty:ty = $default:expr ),* $(,)?
            }
            $( derived {
                $( $(#[doc = $ddoc:literal])* $dfield:ident : $dty:ty = $derive:expr ),* $(,)?
            } )?
        )*
    ) => {
        $(#[doc = $frame_doc])*
        #[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
        pub struct StepRecord {
            $( $(#[doc = $pdoc])* pub $pfield: $pty, )*
            $( $( $(#[doc = $doc])* pub $field: $ty, )* )*
        }

        impl Default for StepRecord {
            fn default() -> Self {
                Self {
                    $( $pfield: $pdefault, )*
                    $( $( $field: $default, )* )*
                }
            }
        }

        /// The JSON messages of the time-series channels, borrowed from a frame.
        pub mod json {
            use super::*;
            $(
                $(#[doc = $cdoc])*
                #[derive(serde::Serialize)]
                pub struct $message<'a> {
                    time_s: f64,
                    $( $field: &'a $ty, )*
                    $( $( $dfield: $dty, )* )?
                }

                impl<'a> $message<'a> {
                    /// The message of `f`.
                    pub fn new(f: &'a StepRecord) -> Self {
                        Self {
                            time_s: f.time_s,
                            $( $field: &f.$field, )*
                            $( $( $dfield: {
                                let derive: fn(&StepRecord) -> $dty = $derive;
                                derive(f)
                            }, )* )?
                        }
                    }
                }
            )*
        }

        /// The JSON Schema of a time-series channel of the frame (`None` for the others).
        pub fn frame_channel_schema(topic: Topic) -> Option<serde_json::Value> {
            use $crate::log::record::{doc_text, object_schema, FieldSchema};
            match topic {
                $(
                    Topic::$topic => Some(object_schema(
                        topic.schema_name(),
                        &doc_text(&[$($cdoc),*]),
                        vec![
                            $( (stringify!($field), <$ty as FieldSchema>::schema(&doc_text(&[$($doc),*]))), )*
                            $( $( (stringify!($dfield), <$dty as FieldSchema>::schema(&doc_text(&[$($ddoc),*]))), )* )?
                        ],
                    )),
                )*
                _ => None,
            }
        }
    };
}

pub(crate) use step_record;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_follow_the_types() {
        assert_eq!(
            <[f64; 3]>::schema("d"),
            json!({ "type": "array", "items": { "type": ["number", "null"] }, "minItems": 3,
                    "maxItems": 3, "description": "d" })
        );
        assert_eq!(
            <[[bool; 2]; 1]>::schema("d")["items"]["items"]["type"],
            "boolean"
        );
        assert_eq!(<Option<[f64; 2]>>::schema("d")["anyOf"][1]["type"], "null");
        assert_eq!(u64::schema("d")["type"], "integer");
        assert_eq!(
            SupportShape::schema("d")["enum"],
            json!(["none", "point", "line", "polygon"])
        );
        assert_eq!(
            doc_text(&[" Trunk origin,", " world frame (m)."]),
            "Trunk origin, world frame (m)."
        );
    }

    #[test]
    fn support_polygon_writes_its_valid_vertices() {
        let p = SupportPolygon::new(&[[1.0, 2.0], [3.0, 4.0]]);
        assert_eq!(serde_json::to_string(&p).unwrap(), "[[1.0,2.0],[3.0,4.0]]");
        let bad = SupportPolygon { count: 9, ..p };
        assert_eq!(bad.points().len(), MAX_SUPPORT_POINTS);
    }
}
