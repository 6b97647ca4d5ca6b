//! Raibert-style foothold planner in the yaw-only heading frame.
//!
//! For a leg with reference point `r` (its hip, or a CoM-centred reference),
//! the horizontal touchdown is, in the heading frame `h` (the world frame
//! rotated by the base yaw only):
//!
//! ```text
//! p_xy = r_xy + (0, s * lateral_offset_m)
//!      + clip(velocity_gain * T_stance * v_cmd,               +-velocity_clip_m)
//!      + clip(feedback_gain * sqrt(z_nom / g) * (v - v_cmd),  +-feedback_clip_m)
//! ```
//!
//! with `s = +1` for left legs and `-1` for right legs, clips per heading axis,
//! and the height `p_z = ground(p_xy) + foot_radius_m` from the ground model.
//! The result is rotated back to the world frame.

use nalgebra::{Vector2, Vector3};

use crate::error::require_non_negative;
use crate::{GaitError, Leg};

use pacc_check::Allowed;
/// Standard gravity in m/s^2 used for the capture-point feedback gain.
pub use pacc_check::GRAVITY_MPS2;

/// Ground height in world z as a function of world x, y.
///
/// Flat ground is [`FlatGround`]; any `Fn(f64, f64) -> f64` works too.
pub trait GroundHeight {
    /// Height of the ground surface (m, world z) at world `(x_m, y_m)`.
    fn height_m(&self, x_m: f64, y_m: f64) -> f64;
}

/// Flat horizontal ground at a fixed height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatGround {
    /// Ground height in world z (m).
    pub height_m: f64,
}

impl GroundHeight for FlatGround {
    fn height_m(&self, _x_m: f64, _y_m: f64) -> f64 {
        self.height_m
    }
}

impl<F: Fn(f64, f64) -> f64> GroundHeight for F {
    fn height_m(&self, x_m: f64, y_m: f64) -> f64 {
        self(x_m, y_m)
    }
}

/// Where the footholds' hip pattern is centred. The planner takes each leg's reference point
/// as given ([`FootholdInput::reference_w`]); the controller that embeds it chooses that point
/// by this setting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FootholdCentre {
    /// On the trunk origin: each foot lands under its hip (the classic Raibert rule).
    Trunk,
    /// On the CoM of the robot plus the payload, the payload taken as a point mass at the hook
    /// with the mass the estimated vertical hook force implies (none when the controller does
    /// not estimate the arm's force). A front payload moves the footprint forward with the
    /// CoM, so that the crawl's three-foot triangles keep containing it
    /// ([`com_centred_reference_w`]).
    LoadedCom,
}

impl FootholdCentre {
    /// Both centres.
    pub const ALL: [FootholdCentre; 2] = [FootholdCentre::Trunk, FootholdCentre::LoadedCom];

    /// The name users type (`trunk`, `loaded_com`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Trunk => "trunk",
            Self::LoadedCom => "loaded_com",
        }
    }
}

pacc_check::serde_by_name!(FootholdCentre, "foothold centre");
pacc_check::any_setting_value!(FootholdCentre);

pacc_check::settings! {
    /// Parameters of the foothold rule (see the [module documentation](self)). The settings
    /// (the first five fields) are the keys of a scenario's `[controller.footholds]` table.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct FootholdParams {
        keys FootholdParamsPatch {
            /// Foothold pattern under the hips, or around the CoM of robot and estimated
            /// payload.
            pub centre: FootholdCentre = Allowed::Any("`trunk`, `loaded_com`");
            /// Touchdown outboard of the hip joint, m (heading-frame y, outward). Default
            /// 0.083: the Aliengo thigh sits 0.083 m outside the hip joint, so with hip
            /// references a standstill touchdown lands at the standing foot position
            /// (y = +-0.134 m).
            pub lateral_offset_m: f64 = Allowed::Closed(0.0, 0.3);
            /// Gain on half a stance of commanded velocity (`T_stance * v_cmd`). Default 0.5:
            /// touchdown half a stance ahead, so the hip passes over the foot at mid-stance.
            pub velocity_gain: f64 = Allowed::Closed(0.0, 2.0);
            /// Gain on the capture-point velocity feedback (multiplies `sqrt(z_nom / g)`).
            /// Default 1.
            pub feedback_gain: f64 = Allowed::Closed(0.0, 5.0);
            /// Clip of that term per axis, m. Default 0.05 (the study's nominal controller's
            /// value): it bounds how far a velocity disturbance moves one foothold.
            pub feedback_clip_m: f64 = Allowed::Closed(0.0, 0.5);
        }
        /// Per-axis clip of the velocity term, m; default `1.5 * 0.35 = 0.525` (1.5 times the
        /// nominal trunk height, the value of the study's nominal controller). At 0.1 m/s a
        /// crawl's velocity term is 0.08 m, so the clip bounds only extreme commands.
        pub velocity_clip_m: f64,
        /// Height of the tracked foot point above the ground at contact, m; default 0.0265
        /// (Aliengo foot sphere radius, the foot point being the sphere's centre).
        pub foot_radius_m: f64,
    }
}

impl Default for FootholdParams {
    fn default() -> Self {
        FootholdParams {
            centre: FootholdCentre::Trunk,
            lateral_offset_m: 0.083,
            velocity_gain: 0.5,
            velocity_clip_m: 1.5 * 0.35,
            feedback_gain: 1.0,
            feedback_clip_m: 0.05,
            foot_radius_m: 0.0265,
        }
    }
}

/// What the planner needs to know about the base and the leg.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootholdInput {
    /// Reference point of the leg in world (m): the hip position expected at
    /// touchdown, or a CoM-centred reference (CoM + yaw-rotated nominal hip
    /// offset). Only x and y are used.
    pub reference_w: Vector3<f64>,
    /// Base yaw (rad): defines the heading frame.
    pub yaw_rad: f64,
    /// Commanded horizontal base velocity, world frame (m/s).
    pub v_cmd_w: Vector2<f64>,
    /// Measured horizontal base velocity, world frame (m/s).
    pub v_meas_w: Vector2<f64>,
    /// Stance duration of the gait `D / f` (s).
    pub stance_duration_s: f64,
    /// Nominal trunk height above the ground (m), e.g. 0.35.
    pub nominal_height_m: f64,
}

/// The touchdown planner.
///
/// ```
/// use nalgebra::{Vector2, Vector3};
/// use pacc_gait::{FlatGround, FootholdInput, FootholdParams, FootholdPlanner, Leg};
///
/// let planner = FootholdPlanner::new(FootholdParams::default())?;
/// let input = FootholdInput {
///     reference_w: Vector3::new(0.2399, 0.051, 0.35),
///     yaw_rad: 0.0,
///     v_cmd_w: Vector2::new(0.1, 0.0),
///     v_meas_w: Vector2::new(0.1, 0.0),
///     stance_duration_s: 1.6,
///     nominal_height_m: 0.35,
/// };
/// let p = planner.touchdown_w(Leg::FL, &input, &FlatGround { height_m: 0.0 });
/// // Half a stance (0.8 s) at 0.1 m/s ahead of the hip, under the thigh.
/// assert!((p.x - (0.2399 + 0.08)).abs() < 1e-12);
/// assert!((p.y - (0.051 + 0.083)).abs() < 1e-12);
/// assert!((p.z - 0.0265).abs() < 1e-12);
/// # Ok::<(), pacc_gait::GaitError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootholdPlanner {
    params: FootholdParams,
}

impl FootholdPlanner {
    /// A planner with validated parameters: clips, gains and the foot radius
    /// non-negative, the lateral offset finite.
    pub fn new(params: FootholdParams) -> Result<Self, GaitError> {
        params.check_settings().map_err(GaitError::Setting)?;
        require_non_negative("velocity_clip_m", params.velocity_clip_m)?;
        require_non_negative("foot_radius_m", params.foot_radius_m)?;
        Ok(FootholdPlanner { params })
    }

    /// The parameters in use.
    pub fn params(&self) -> &FootholdParams {
        &self.params
    }

    /// World-frame touchdown position of `leg`'s foot point (m).
    ///
    /// A non-positive or non-finite `nominal_height_m` disables the feedback
    /// term; a non-finite `stance_duration_s` (e.g. while standing) disables
    /// the velocity term.
    pub fn touchdown_w<G: GroundHeight + ?Sized>(
        &self,
        leg: Leg,
        input: &FootholdInput,
        ground: &G,
    ) -> Vector3<f64> {
        let p = &self.params;
        let v_cmd_h = world_to_heading(input.yaw_rad, &input.v_cmd_w);
        let v_meas_h = world_to_heading(input.yaw_rad, &input.v_meas_w);

        let stance_s = finite_or_zero(input.stance_duration_s);
        let velocity_term_h = clip(v_cmd_h * (p.velocity_gain * stance_s), p.velocity_clip_m);
        let feedback_gain_s = if input.nominal_height_m.is_finite() && input.nominal_height_m > 0.0
        {
            p.feedback_gain * (input.nominal_height_m / GRAVITY_MPS2).sqrt()
        } else {
            0.0
        };
        let feedback_term_h = clip((v_meas_h - v_cmd_h) * feedback_gain_s, p.feedback_clip_m);
        let lateral_h = Vector2::new(0.0, leg.lateral_sign() * p.lateral_offset_m);
        let shift_h = lateral_h + velocity_term_h + feedback_term_h;
        let shift_w = heading_to_world(input.yaw_rad, &shift_h);
        let x_m = input.reference_w.x + shift_w.x;
        let y_m = input.reference_w.y + shift_w.y;
        Vector3::new(x_m, y_m, ground.height_m(x_m, y_m) + p.foot_radius_m)
    }

    /// Touchdowns of all four legs for per-leg reference points (order FL,
    /// FR, RL, RR) and shared base motion (the `reference_w` of `input` is
    /// replaced by each leg's entry).
    pub fn touchdowns_w<G: GroundHeight + ?Sized>(
        &self,
        references_w: &[Vector3<f64>; 4],
        input: &FootholdInput,
        ground: &G,
    ) -> [Vector3<f64>; 4] {
        Leg::ALL.map(|leg| {
            let leg_input = FootholdInput {
                reference_w: references_w[leg.index()],
                ..*input
            };
            self.touchdown_w(leg, &leg_input, ground)
        })
    }
}

/// A CoM-centred reference point: `com_w` plus the leg's nominal horizontal
/// offset `offset_h` (m, heading frame, e.g. the hip's body-frame x, y)
/// rotated by the base yaw. With a front payload the CoM sits forward of the
/// trunk's centre, and footholds centred on it keep the crawl's support
/// triangles around it. The z of the result is `com_w.z` (unused by the
/// planner).
pub fn com_centred_reference_w(
    com_w: &Vector3<f64>,
    yaw_rad: f64,
    offset_h: &Vector2<f64>,
) -> Vector3<f64> {
    let offset_w = heading_to_world(yaw_rad, offset_h);
    Vector3::new(com_w.x + offset_w.x, com_w.y + offset_w.y, com_w.z)
}

/// Rotate a horizontal vector from the heading frame to the world frame.
fn heading_to_world(yaw_rad: f64, v_h: &Vector2<f64>) -> Vector2<f64> {
    let (sin_yaw, cos_yaw) = yaw_rad.sin_cos();
    Vector2::new(
        cos_yaw * v_h.x - sin_yaw * v_h.y,
        sin_yaw * v_h.x + cos_yaw * v_h.y,
    )
}

/// Rotate a horizontal vector from the world frame to the heading frame.
fn world_to_heading(yaw_rad: f64, v_w: &Vector2<f64>) -> Vector2<f64> {
    heading_to_world(-yaw_rad, v_w)
}

fn finite_or_zero(value: f64) -> f64 {
    if value.is_finite() {
        value
    } else {
        0.0
    }
}

/// Per-axis clip to `+-limit`.
fn clip(v: Vector2<f64>, limit: f64) -> Vector2<f64> {
    v.map(|c| c.clamp(-limit, limit))
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f64::consts::FRAC_PI_2;

    const FLAT: FlatGround = FlatGround { height_m: 0.0 };

    fn input(v_cmd: (f64, f64), v_meas: (f64, f64), yaw_rad: f64) -> FootholdInput {
        FootholdInput {
            reference_w: Vector3::new(1.0, 2.0, 0.35),
            yaw_rad,
            v_cmd_w: Vector2::new(v_cmd.0, v_cmd.1),
            v_meas_w: Vector2::new(v_meas.0, v_meas.1),
            stance_duration_s: 1.6,
            nominal_height_m: 0.35,
        }
    }

    fn planner(lateral_offset_m: f64) -> FootholdPlanner {
        FootholdPlanner::new(FootholdParams {
            lateral_offset_m,
            ..FootholdParams::default()
        })
        .unwrap()
    }

    #[test]
    fn zero_velocity_lands_at_the_reference() {
        let p = planner(0.0).touchdown_w(Leg::RR, &input((0.0, 0.0), (0.0, 0.0), 0.7), &FLAT);
        assert_eq!(p, Vector3::new(1.0, 2.0, 0.0265));
    }

    #[test]
    fn lateral_offset_points_outward_in_the_heading_frame() {
        let planner = planner(0.083);
        // Yaw 90 deg: the robot faces +y world, its left is -x world.
        let left = planner.touchdown_w(Leg::FL, &input((0.0, 0.0), (0.0, 0.0), FRAC_PI_2), &FLAT);
        let right = planner.touchdown_w(Leg::RR, &input((0.0, 0.0), (0.0, 0.0), FRAC_PI_2), &FLAT);
        assert!((left - Vector3::new(1.0 - 0.083, 2.0, 0.0265)).norm() < 1e-12);
        assert!((right - Vector3::new(1.0 + 0.083, 2.0, 0.0265)).norm() < 1e-12);
    }

    #[test]
    fn commanded_velocity_moves_half_a_stance_ahead() {
        let p = planner(0.0).touchdown_w(Leg::FL, &input((0.1, -0.05), (0.1, -0.05), 0.3), &FLAT);
        assert!((p.x - (1.0 + 0.8 * 0.1)).abs() < 1e-12);
        assert!((p.y - (2.0 - 0.8 * 0.05)).abs() < 1e-12);
    }

    #[test]
    fn velocity_error_moves_the_foot_by_the_capture_gain() {
        let gain_s = (0.35f64 / 9.81).sqrt();
        // Faster than commanded: step further forward; drifting right: step right.
        let p = planner(0.0).touchdown_w(Leg::FR, &input((0.1, 0.0), (0.14, -0.02), 0.0), &FLAT);
        assert!((p.x - (1.0 + 0.08 + gain_s * 0.04)).abs() < 1e-12);
        assert!((p.y - (2.0 - gain_s * 0.02)).abs() < 1e-12);
        // Slower than commanded: step shorter.
        let q = planner(0.0).touchdown_w(Leg::FR, &input((0.1, 0.0), (0.06, 0.0), 0.0), &FLAT);
        assert!((q.x - (1.0 + 0.08 - gain_s * 0.04)).abs() < 1e-12);
    }

    #[test]
    fn clips_hold_per_heading_axis() {
        let planner = planner(0.0);
        // Feedback term: error of 1 m/s along the heading x axis (world +y at yaw 90 deg).
        let p = planner.touchdown_w(Leg::FL, &input((0.0, 0.0), (0.0, 1.0), FRAC_PI_2), &FLAT);
        assert!((p.x - 1.0).abs() < 1e-12);
        assert!((p.y - (2.0 + 0.05)).abs() < 1e-12);
        // Velocity term: 0.8 s * 2 m/s = 1.6 m is clipped to 0.525 m; the
        // error term is zero.
        let p = planner.touchdown_w(Leg::FL, &input((-2.0, 0.0), (-2.0, 0.0), 0.0), &FLAT);
        assert!((p.x - (1.0 - 0.525)).abs() < 1e-12);
    }

    #[test]
    fn ground_height_is_taken_at_the_touchdown() {
        let slope = |x_m: f64, _y_m: f64| 0.1 * x_m;
        let p = planner(0.0).touchdown_w(Leg::FL, &input((0.1, 0.0), (0.1, 0.0), 0.0), &slope);
        assert!((p.z - (0.1 * 1.08 + 0.0265)).abs() < 1e-12);
    }

    #[test]
    fn all_legs_at_once_match_single_calls() {
        let planner = planner(0.083);
        let refs = [
            Vector3::new(0.24, 0.05, 0.35),
            Vector3::new(0.24, -0.05, 0.35),
            Vector3::new(-0.24, 0.05, 0.35),
            Vector3::new(-0.24, -0.05, 0.35),
        ];
        let base = input((0.1, 0.0), (0.12, 0.01), 0.2);
        let all = planner.touchdowns_w(&refs, &base, &FLAT);
        for leg in Leg::ALL {
            let single = FootholdInput {
                reference_w: refs[leg.index()],
                ..base
            };
            assert_eq!(all[leg.index()], planner.touchdown_w(leg, &single, &FLAT));
        }
    }

    #[test]
    fn unusable_durations_and_heights_disable_their_term() {
        let planner = planner(0.0);
        let mut standing = input((0.1, 0.0), (0.5, 0.0), 0.0);
        standing.stance_duration_s = f64::INFINITY;
        let p = planner.touchdown_w(Leg::FL, &standing, &FLAT);
        assert!((p.x - (1.0 + 0.05)).abs() < 1e-12, "feedback only, clipped");
        standing.nominal_height_m = 0.0;
        let p = planner.touchdown_w(Leg::FL, &standing, &FLAT);
        assert_eq!(p, Vector3::new(1.0, 2.0, 0.0265));
    }

    #[test]
    fn com_centred_reference_rotates_the_offset_with_yaw() {
        let com_w = Vector3::new(1.0, 2.0, 0.4);
        let r = com_centred_reference_w(&com_w, FRAC_PI_2, &Vector2::new(0.24, 0.05));
        assert!((r - Vector3::new(1.0 - 0.05, 2.0 + 0.24, 0.4)).norm() < 1e-12);
    }

    #[test]
    fn bad_parameters_are_rejected() {
        let err = FootholdPlanner::new(FootholdParams {
            feedback_clip_m: -0.05,
            ..FootholdParams::default()
        })
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "`feedback_clip_m` = -0.05 is out of range (allowed: [0, 0.5])"
        );
        assert!(FootholdPlanner::new(FootholdParams {
            lateral_offset_m: f64::NAN,
            ..FootholdParams::default()
        })
        .is_err());
    }
}
