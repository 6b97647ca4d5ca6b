//! Schemas of the channels.
//!
//! The 3D-view channels use the protobuf schemas (`FileDescriptorSet`s) of Foxglove's
//! well-known types as the `foxglove` crate ships them: nothing of them is written here. The
//! project schemas (`pacc.*`) are JSON Schemas of the time series, generated with the frame
//! (`record.rs`); numbers are nullable because non-finite values (a diverging run) are written
//! as `null`.

use std::borrow::Cow;

use foxglove::messages::{FrameTransforms, JointStates, SceneUpdate};
use foxglove::{Encode, Schema};
use serde_json::Value;

use super::channel::Topic;
use crate::step::frame_channel_schema;

/// The schema of a channel, as written to the file and advertised to live-view clients.
pub fn channel_schema(topic: Topic) -> Schema {
    let well_known = match topic {
        Topic::Tf => FrameTransforms::get_schema(),
        Topic::Robot | Topic::Scene => SceneUpdate::get_schema(),
        Topic::JointStates => JointStates::get_schema(),
        _ => None,
    };
    well_known.unwrap_or_else(|| Schema {
        name: topic.schema_name().to_owned(),
        encoding: topic.encoding().schema_encoding().to_owned(),
        data: Cow::Owned(json_schema(topic).to_string().into_bytes()),
    })
}

/// The JSON Schema of a project channel (`Value::Null` for the Foxglove channels), generated
/// from the declaration of [`super::StepRecord`].
pub fn json_schema(topic: Topic) -> Value {
    frame_channel_schema(topic).unwrap_or(Value::Null)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::channel::Encoding;

    #[test]
    fn schema_names_and_encodings_match_the_topics() {
        for topic in Topic::ALL {
            let schema = channel_schema(topic);
            assert_eq!(schema.name, topic.schema_name(), "{topic:?}");
            assert_eq!(
                schema.encoding,
                topic.encoding().schema_encoding(),
                "{topic:?}"
            );
            assert!(!schema.data.is_empty(), "{topic:?}");
            if topic.encoding() == Encoding::Json {
                assert_eq!(
                    json_schema(topic)["title"],
                    topic.schema_name(),
                    "{topic:?}"
                );
            }
        }
    }

    #[test]
    fn project_schemas_require_time() {
        for topic in Topic::ALL {
            if topic.encoding() == Encoding::Json {
                let required = json_schema(topic)["required"].as_array().unwrap().clone();
                assert!(required.contains(&Value::from("time_s")), "{topic:?}");
            }
        }
    }
}
