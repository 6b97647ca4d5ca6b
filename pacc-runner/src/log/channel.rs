//! The catalogue of channels a run log contains: topic, schema name and how often each is
//! written.

/// One channel of the run log. Every channel carries JSON messages described by a JSON Schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Topic {
    /// `/tf`: the world -> trunk transform (`foxglove.FrameTransforms`), at the scene rate.
    Tf,
    /// `/scene`: robot, arm, payload, support polygon, ZMP and hook force for the 3D view
    /// (`foxglove.SceneUpdate`), at the scene rate.
    Scene,
    /// `/base`: trunk pose and twist, roll/pitch/yaw and the robot CoM, at the scalar rate.
    Base,
    /// `/joints`: leg joint positions, velocities and torques, at the scalar rate.
    Joints,
    /// `/arm`: passive-arm joint positions and velocities, hook and payload positions, at the
    /// scalar rate.
    Arm,
    /// `/ee_force`: estimated and true force on the robot at the hook, at the scalar rate.
    EeForce,
    /// `/zmp`: true and estimated ZMP, ZMP margin and the support polygon, at the scalar rate.
    Zmp,
    /// `/contacts`: true and planned contacts, feet positions, true and MPC ground reaction
    /// forces, at the scalar rate.
    Contacts,
    /// `/mpc`: solve time, iterations, status and failure count, on every tick with a solve.
    Mpc,
}

impl Topic {
    /// Number of channels.
    pub const COUNT: usize = 9;

    /// Every channel, in the order of their channel ids.
    pub const ALL: [Topic; Topic::COUNT] = [
        Topic::Tf,
        Topic::Scene,
        Topic::Base,
        Topic::Joints,
        Topic::Arm,
        Topic::EeForce,
        Topic::Zmp,
        Topic::Contacts,
        Topic::Mpc,
    ];

    /// Topic name in the file.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Tf => "/tf",
            Topic::Scene => "/scene",
            Topic::Base => "/base",
            Topic::Joints => "/joints",
            Topic::Arm => "/arm",
            Topic::EeForce => "/ee_force",
            Topic::Zmp => "/zmp",
            Topic::Contacts => "/contacts",
            Topic::Mpc => "/mpc",
        }
    }

    /// Name of the channel's schema (Foxglove's well-known names for the 3D view).
    pub fn schema_name(self) -> &'static str {
        match self {
            Topic::Tf => "foxglove.FrameTransforms",
            Topic::Scene => "foxglove.SceneUpdate",
            Topic::Base => "pacc.Base",
            Topic::Joints => "pacc.Joints",
            Topic::Arm => "pacc.Arm",
            Topic::EeForce => "pacc.EeForce",
            Topic::Zmp => "pacc.Zmp",
            Topic::Contacts => "pacc.Contacts",
            Topic::Mpc => "pacc.Mpc",
        }
    }

    /// Index of the channel in [`Topic::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// MCAP message encoding of every channel.
pub const MESSAGE_ENCODING: &str = "json";
/// MCAP schema encoding of every channel.
pub const SCHEMA_ENCODING: &str = "jsonschema";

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
                    assert_ne!(a.schema_name(), b.schema_name());
                }
            }
        }
    }
}
