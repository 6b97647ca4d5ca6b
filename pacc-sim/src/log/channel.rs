//! The catalogue of channels a run log contains: topic, schema name and how often each is
//! written.

/// One channel of the run log.
///
/// The 3D-view channels (`/tf`, `/robot`, `/scene`, `/joint_states`) carry Foxglove's official
/// well-known message types, protobuf-encoded with the schemas the `foxglove` crate ships; the
/// time series (`/base` .. `/mpc`) are JSON messages with the project's JSON Schemas (`pacc.*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    /// `/tf`: a frame per body (parent body -> body) and per foot (`foxglove.FrameTransforms`),
    /// at the scene rate.
    Tf,
    /// `/robot`: the robot's shapes, each in its body's frame (`foxglove.SceneUpdate`), once at
    /// the start (and again for each new live-view subscriber).
    Robot,
    /// `/scene`: contacts, support polygon, ZMP, CoM and hook forces for the 3D view
    /// (`foxglove.SceneUpdate`), at the scene rate.
    Scene,
    /// `/joint_states`: leg and arm joint positions, velocities and leg torques
    /// (`foxglove.JointStates`), at the scalar rate.
    JointStates,
    /// `/base`: trunk pose and twist, roll/pitch/yaw and the robot CoM, at the scalar rate.
    Base,
    /// `/arm`: passive-arm joint positions and velocities, hook and payload positions, at the
    /// scalar rate.
    Arm,
    /// `/hook_force`: the force on the robot at the hook, simulator and controller estimate,
    /// at the scalar rate.
    HookForce,
    /// `/zmp`: true and estimated ZMP, ZMP margin and the support polygon, at the scalar rate.
    Zmp,
    /// `/contacts`: true and planned contacts, feet positions, true and MPC ground reaction
    /// forces, at the scalar rate.
    Contacts,
    /// `/mpc`: solve time, iterations, status and failure count, on every tick with a solve.
    Mpc,
    /// `/disturbance`: what the scenario's events apply (push, hook impulse, payload mass), at
    /// the scalar rate in runs with events.
    Disturbance,
}

/// How a channel's messages are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// Protobuf messages, schema = a protobuf `FileDescriptorSet` (Foxglove's types).
    Protobuf,
    /// JSON messages, schema = a JSON Schema (the project's types).
    Json,
}

impl Encoding {
    /// MCAP message encoding (`protobuf`, `json`).
    pub fn message_encoding(self) -> &'static str {
        match self {
            Encoding::Protobuf => "protobuf",
            Encoding::Json => "json",
        }
    }

    /// MCAP schema encoding (`protobuf`, `jsonschema`).
    pub fn schema_encoding(self) -> &'static str {
        match self {
            Encoding::Protobuf => "protobuf",
            Encoding::Json => "jsonschema",
        }
    }
}

impl Topic {
    /// Number of channels.
    pub const COUNT: usize = 11;

    /// Every channel, in the order of their channel ids.
    pub const ALL: [Topic; Topic::COUNT] = [
        Topic::Tf,
        Topic::Robot,
        Topic::Scene,
        Topic::JointStates,
        Topic::Base,
        Topic::Arm,
        Topic::HookForce,
        Topic::Zmp,
        Topic::Contacts,
        Topic::Mpc,
        Topic::Disturbance,
    ];

    /// Topic name in the file.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Tf => "/tf",
            Topic::Robot => "/robot",
            Topic::Scene => "/scene",
            Topic::JointStates => "/joint_states",
            Topic::Base => "/base",
            Topic::Arm => "/arm",
            Topic::HookForce => "/hook_force",
            Topic::Zmp => "/zmp",
            Topic::Contacts => "/contacts",
            Topic::Mpc => "/mpc",
            Topic::Disturbance => "/disturbance",
        }
    }

    /// Name of the channel's schema (Foxglove's well-known names for the 3D view).
    pub fn schema_name(self) -> &'static str {
        match self {
            Topic::Tf => "foxglove.FrameTransforms",
            Topic::Robot | Topic::Scene => "foxglove.SceneUpdate",
            Topic::JointStates => "foxglove.JointStates",
            Topic::Base => "pacc.Base",
            Topic::Arm => "pacc.Arm",
            Topic::HookForce => "pacc.HookForce",
            Topic::Zmp => "pacc.Zmp",
            Topic::Contacts => "pacc.Contacts",
            Topic::Mpc => "pacc.Mpc",
            Topic::Disturbance => "pacc.Disturbance",
        }
    }

    /// Encoding of the channel's messages and schema.
    pub fn encoding(self) -> Encoding {
        match self {
            Topic::Tf | Topic::Robot | Topic::Scene | Topic::JointStates => Encoding::Protobuf,
            _ => Encoding::Json,
        }
    }

    /// Index of the channel in [`Topic::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_matches_position_in_all() {
        for (i, topic) in Topic::ALL.iter().enumerate() {
            assert_eq!(topic.index(), i);
        }
    }

    #[test]
    fn names_are_unique() {
        for a in Topic::ALL {
            for b in Topic::ALL {
                if a != b {
                    assert_ne!(a.name(), b.name());
                }
            }
        }
    }
}
