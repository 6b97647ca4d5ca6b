//! Swing-foot trajectory from lift-off to touchdown.
//!
//! The nominal curve, with `tau = t / T` in `[0, 1]`:
//!
//! ```text
//! p(t)   = start + (target - start) * s(tau) + e_z * h_extra * b(tau)
//! s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5            (minimum-jerk ramp 0 -> 1)
//! b(tau) = 64 tau^3 (1 - tau)^3                       (bump, b(1/2) = 1)
//! h_extra = max(start_z, target_z) + apex_height_m - (start_z + target_z) / 2
//! ```
//!
//! so the foot is `apex_height_m` above the higher end point at mid-swing
//! (exactly the apex for level end points), and position, velocity and
//! acceleration are continuous with zero velocity and acceleration at both
//! ends (no acceleration jump at lift-off, a soft touchdown).
//!
//! [`SwingTrajectory::retarget`] moves the touchdown during the swing by
//! adding a correction that is a quintic in time from the current correction
//! (its value, rate and acceleration, zero before the first retarget) to the
//! new offset with zero rate and acceleration at touchdown: the curve keeps its
//! shape and stays continuous in position, velocity and acceleration. The
//! state is a fixed set of numbers, however often the target moves.

use nalgebra::Vector3;

use crate::error::{require_finite, require_non_negative, require_positive, RangeError};
use crate::GaitError;

/// Desired foot motion at one instant, world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingSample {
    /// Position (m).
    pub pos_w: Vector3<f64>,
    /// Velocity (m/s).
    pub vel_w: Vector3<f64>,
    /// Acceleration (m/s^2).
    pub acc_w: Vector3<f64>,
}

/// A swing-foot curve (see the [module documentation](self)).
///
/// ```
/// use nalgebra::Vector3;
/// use pacc_gait::SwingTrajectory;
///
/// let start = Vector3::new(0.0, 0.134, 0.0265);
/// let target = Vector3::new(0.1, 0.134, 0.0265);
/// let mut swing = SwingTrajectory::new(start, target, 0.08, 0.4)?;
/// let mid = swing.sample(0.2);
/// assert!((mid.pos_w.z - (0.0265 + 0.08)).abs() < 1e-12);
/// assert!((mid.pos_w.x - 0.05).abs() < 1e-12);
///
/// // Touchdown moved 2 cm forward at 0.25 s: no jump in position or velocity.
/// let before = swing.sample(0.25);
/// swing.retarget(0.25, Vector3::new(0.12, 0.134, 0.0265))?;
/// let after = swing.sample(0.25);
/// assert!((after.pos_w - before.pos_w).norm() < 1e-12);
/// assert!((after.vel_w - before.vel_w).norm() < 1e-12);
/// assert!((swing.sample(0.4).pos_w.x - 0.12).abs() < 1e-12);
/// # Ok::<(), pacc_gait::GaitError>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwingTrajectory {
    start_w: Vector3<f64>,
    nominal_target_w: Vector3<f64>,
    target_w: Vector3<f64>,
    apex_height_m: f64,
    bump_height_m: f64,
    duration_s: f64,
    correction: Correction,
}

/// Quintic correction `c(t) = sum_k coeffs[k] (t - t0)^k` for `t >= t0`,
/// constant `coeffs[0]` before.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Correction {
    t0_s: f64,
    coeffs: [Vector3<f64>; 6],
}

impl Correction {
    fn zero() -> Self {
        Correction {
            t0_s: 0.0,
            coeffs: [Vector3::zeros(); 6],
        }
    }

    /// Value, first and second time derivative at `t_s`.
    fn eval(&self, t_s: f64) -> [Vector3<f64>; 3] {
        let u = (t_s - self.t0_s).max(0.0);
        let c = &self.coeffs;
        let pos = c[0] + (c[1] + (c[2] + (c[3] + (c[4] + c[5] * u) * u) * u) * u) * u;
        let vel = c[1] + (c[2] * 2.0 + (c[3] * 3.0 + (c[4] * 4.0 + c[5] * 5.0 * u) * u) * u) * u;
        let acc = c[2] * 2.0 + (c[3] * 6.0 + (c[4] * 12.0 + c[5] * 20.0 * u) * u) * u;
        [pos, vel, acc]
    }

    /// Quintic over `[t0, t0 + length]` from `(p0, v0, a0)` to `(p1, 0, 0)`.
    fn quintic(t0_s: f64, length_s: f64, start: [Vector3<f64>; 3], p1: Vector3<f64>) -> Self {
        let [p0, v0, a0] = start;
        let l = length_s;
        let d = p1 - p0;
        Correction {
            t0_s,
            coeffs: [
                p0,
                v0,
                a0 * 0.5,
                (d * 20.0 - v0 * (12.0 * l) - a0 * (3.0 * l * l)) / (2.0 * l.powi(3)),
                (d * -30.0 + v0 * (16.0 * l) + a0 * (3.0 * l * l)) / (2.0 * l.powi(4)),
                (d * 12.0 - v0 * (6.0 * l) - a0 * (l * l)) / (2.0 * l.powi(5)),
            ],
        }
    }
}

impl SwingTrajectory {
    /// A swing from `start_w` (lift-off) to `target_w` (touchdown), world
    /// frame (m), peaking `apex_height_m` (>= 0) above the higher end point at
    /// mid-swing, lasting `duration_s` (> 0).
    pub fn new(
        start_w: Vector3<f64>,
        target_w: Vector3<f64>,
        apex_height_m: f64,
        duration_s: f64,
    ) -> Result<Self, GaitError> {
        check_point("start_w", &start_w)?;
        check_point("target_w", &target_w)?;
        require_non_negative("apex_height_m", apex_height_m)?;
        require_positive("duration_s", duration_s)?;
        let bump_height_m =
            start_w.z.max(target_w.z) + apex_height_m - 0.5 * (start_w.z + target_w.z);
        Ok(SwingTrajectory {
            start_w,
            nominal_target_w: target_w,
            target_w,
            apex_height_m,
            bump_height_m,
            duration_s,
            correction: Correction::zero(),
        })
    }

    /// Lift-off position, world (m).
    pub fn start_w(&self) -> Vector3<f64> {
        self.start_w
    }

    /// Current touchdown target, world (m).
    pub fn target_w(&self) -> Vector3<f64> {
        self.target_w
    }

    /// Apex height above the higher end point of the original curve (m).
    pub fn apex_height_m(&self) -> f64 {
        self.apex_height_m
    }

    /// Swing duration (s).
    pub fn duration_s(&self) -> f64 {
        self.duration_s
    }

    /// Desired foot position, velocity and acceleration `t_s` seconds after
    /// lift-off. Before 0 the foot holds the start, after the duration the
    /// target (zero velocity and acceleration).
    pub fn sample(&self, t_s: f64) -> SwingSample {
        let t_s = t_s.clamp(0.0, self.duration_s);
        let inv_t = 1.0 / self.duration_s;
        let tau = t_s * inv_t;
        let (s, ds, dds) = min_jerk(tau);
        let (b, db, ddb) = bump(tau);
        let span = self.nominal_target_w - self.start_w;
        let up = Vector3::z() * self.bump_height_m;
        let [c_pos, c_vel, c_acc] = self.correction.eval(t_s);
        SwingSample {
            pos_w: self.start_w + span * s + up * b + c_pos,
            vel_w: (span * ds + up * db) * inv_t + c_vel,
            acc_w: (span * dds + up * ddb) * (inv_t * inv_t) + c_acc,
        }
    }

    /// Move the touchdown to `new_target_w` at time `t_s` after lift-off
    /// (`0 <= t_s < duration_s`). The curve from `t_s` on keeps position,
    /// velocity and acceleration continuous and ends at the new target with
    /// zero velocity. The correction's acceleration grows like
    /// `1 / (duration - t_s)^2`: retargeting just before touchdown is legal
    /// but demands large accelerations, so callers usually freeze the target
    /// late in the swing. Only times from `t_s` on are meaningful afterwards:
    /// the curve is not kept for the past.
    pub fn retarget(&mut self, t_s: f64, new_target_w: Vector3<f64>) -> Result<(), GaitError> {
        check_point("new_target_w", &new_target_w)?;
        if !(t_s.is_finite() && t_s >= 0.0 && t_s < self.duration_s) {
            return Err(GaitError::OutOfRange(RangeError {
                field: "t_s",
                value: t_s,
                allowed: "[0, duration_s)",
            }));
        }
        let current = self.correction.eval(t_s);
        self.correction = Correction::quintic(
            t_s,
            self.duration_s - t_s,
            current,
            new_target_w - self.nominal_target_w,
        );
        self.target_w = new_target_w;
        Ok(())
    }
}

fn check_point(field: &'static str, p: &Vector3<f64>) -> Result<(), GaitError> {
    for value in p.iter() {
        require_finite(field, *value)?;
    }
    Ok(())
}

/// `s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5` and its first two derivatives.
fn min_jerk(tau: f64) -> (f64, f64, f64) {
    let t2 = tau * tau;
    let t3 = t2 * tau;
    (
        t3 * (10.0 - 15.0 * tau + 6.0 * t2),
        30.0 * t2 * (1.0 - tau) * (1.0 - tau),
        60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau),
    )
}

/// `b(tau) = 64 tau^3 (1 - tau)^3` and its first two derivatives.
fn bump(tau: f64) -> (f64, f64, f64) {
    let w = tau * (1.0 - tau);
    let dw = 1.0 - 2.0 * tau;
    // b = 64 w^3, b' = 192 w^2 w', b'' = 384 w w'^2 + 192 w^2 w'' with w'' = -2.
    (
        64.0 * w * w * w,
        192.0 * w * w * dw,
        384.0 * w * dw * dw - 384.0 * w * w,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    fn level_swing() -> SwingTrajectory {
        SwingTrajectory::new(
            Vector3::new(0.3, 0.13, 0.0265),
            Vector3::new(0.45, 0.10, 0.0265),
            0.08,
            0.4,
        )
        .unwrap()
    }

    fn assert_close(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64, what: &str) {
        assert!((a - b).norm() <= tol, "{what}: {a:?} vs {b:?}");
    }

    #[test]
    fn end_points_are_exact_with_zero_velocity_and_acceleration() {
        let swing = level_swing();
        let lift = swing.sample(0.0);
        let land = swing.sample(0.4);
        assert_eq!(lift.pos_w, swing.start_w());
        assert_close(&land.pos_w, &swing.target_w(), 1e-15, "touchdown");
        for s in [lift, land] {
            assert_close(&s.vel_w, &Vector3::zeros(), 1e-12, "end velocity");
            assert_close(&s.acc_w, &Vector3::zeros(), 1e-12, "end acceleration");
        }
        // Outside the swing the foot holds its end points.
        assert_eq!(swing.sample(-1.0), lift);
        assert_close(&swing.sample(5.0).pos_w, &swing.target_w(), 1e-15, "after");
    }

    #[test]
    fn apex_is_reached_at_mid_swing() {
        let swing = level_swing();
        let mid = swing.sample(0.2);
        assert!((mid.pos_w.z - (0.0265 + 0.08)).abs() < 1e-12);
        assert!(mid.vel_w.z.abs() < 1e-12);
        let mid_xy = (swing.start_w().xy() + swing.target_w().xy()) * 0.5;
        assert!((mid.pos_w.xy() - mid_xy).norm() < 1e-12, "mid-swing xy");
        let highest = (0..=400)
            .map(|k| swing.sample(k as f64 * 0.001).pos_w.z)
            .fold(f64::MIN, f64::max);
        assert!((highest - mid.pos_w.z).abs() < 1e-12);
    }

    #[test]
    fn apex_clears_the_higher_end_point() {
        let swing = SwingTrajectory::new(
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.2, 0.0, 0.1),
            0.05,
            0.5,
        )
        .unwrap();
        assert!((swing.sample(0.25).pos_w.z - 0.15).abs() < 1e-12);
        assert_close(
            &swing.sample(0.5).pos_w,
            &Vector3::new(0.2, 0.0, 0.1),
            1e-15,
            "touchdown",
        );
    }

    #[test]
    fn bad_arguments_are_rejected() {
        let p = Vector3::zeros();
        let err = SwingTrajectory::new(p, p, 0.08, 0.0).unwrap_err();
        assert_eq!(
            err,
            GaitError::OutOfRange(RangeError {
                field: "duration_s",
                value: 0.0,
                allowed: "> 0"
            })
        );
        assert!(SwingTrajectory::new(p, p, -0.01, 0.3).is_err());
        assert!(SwingTrajectory::new(Vector3::new(f64::NAN, 0.0, 0.0), p, 0.08, 0.3).is_err());
        let mut swing = level_swing();
        let err = swing.retarget(0.4, p).unwrap_err();
        assert!(matches!(
            err,
            GaitError::OutOfRange(RangeError { field: "t_s", .. })
        ));
        assert!(swing.retarget(-0.1, p).is_err());
        assert_eq!(swing, level_swing());
    }

    #[test]
    fn repeated_retargets_stay_continuous_and_land_on_the_last_target() {
        let mut swing = level_swing();
        let targets = [
            (0.05, Vector3::new(0.47, 0.10, 0.0265)),
            (0.18, Vector3::new(0.44, 0.12, 0.03)),
            (0.31, Vector3::new(0.46, 0.11, 0.0265)),
        ];
        for (t_s, target) in targets {
            let before = swing.sample(t_s);
            swing.retarget(t_s, target).unwrap();
            let after = swing.sample(t_s);
            assert_close(&after.pos_w, &before.pos_w, 1e-12, "position");
            assert_close(&after.vel_w, &before.vel_w, 1e-12, "velocity");
            assert_close(&after.acc_w, &before.acc_w, 1e-9, "acceleration");
        }
        let land = swing.sample(0.4);
        assert_close(&land.pos_w, &targets[2].1, 1e-12, "touchdown");
        assert_close(&land.vel_w, &Vector3::zeros(), 1e-9, "touchdown velocity");
        assert_close(
            &land.acc_w,
            &Vector3::zeros(),
            1e-7,
            "touchdown acceleration",
        );
        assert_eq!(swing.target_w(), targets[2].1);
    }

    fn point() -> impl Strategy<Value = Vector3<f64>> {
        (-1.0f64..1.0, -1.0f64..1.0, -0.1f64..0.1).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    /// Central differences of position and velocity against the analytic
    /// velocity and acceleration.
    fn check_derivatives(swing: &SwingTrajectory, t_s: f64) -> Result<(), TestCaseError> {
        let h = 1e-6;
        let (a, b) = (swing.sample(t_s - h), swing.sample(t_s + h));
        let s = swing.sample(t_s);
        let vel_fd = (b.pos_w - a.pos_w) / (2.0 * h);
        let acc_fd = (b.vel_w - a.vel_w) / (2.0 * h);
        let scale = 1.0 + s.vel_w.norm();
        prop_assert!(
            (vel_fd - s.vel_w).norm() < 1e-5 * scale,
            "vel {:?} vs {:?}",
            vel_fd,
            s.vel_w
        );
        let scale = 1.0 + s.acc_w.norm();
        prop_assert!(
            (acc_fd - s.acc_w).norm() < 1e-4 * scale,
            "acc {:?} vs {:?}",
            acc_fd,
            s.acc_w
        );
        Ok(())
    }

    proptest! {
        // Fixed seed: CI runs are reproducible; no regression files in the tree.
        #![proptest_config(ProptestConfig {
            cases: 200,
            rng_seed: RngSeed::Fixed(0x5eed0002),
            failure_persistence: None,
            ..ProptestConfig::default()
        })]

        #[test]
        fn derivatives_match_finite_differences(
            start in point(),
            target in point(),
            new_target in point(),
            apex in 0.0f64..0.15,
            duration in 0.1f64..1.0,
            t_frac in 0.01f64..0.99,
            retarget_frac in 0.0f64..0.8,
        ) {
            let mut swing = SwingTrajectory::new(start, target, apex, duration).unwrap();
            check_derivatives(&swing, t_frac * duration)?;
            let t_r = retarget_frac * duration;
            let before = swing.sample(t_r);
            swing.retarget(t_r, new_target).unwrap();
            let after = swing.sample(t_r);
            prop_assert!((after.pos_w - before.pos_w).norm() < 1e-12);
            prop_assert!((after.vel_w - before.vel_w).norm() < 1e-9);
            let t_after = t_r + t_frac * (duration - t_r);
            if t_after - t_r > 1e-4 && duration - t_after > 1e-4 {
                check_derivatives(&swing, t_after)?;
            }
            let land = swing.sample(duration);
            prop_assert!((land.pos_w - new_target).norm() < 1e-12);
            prop_assert!(land.vel_w.norm() < 1e-9 * (1.0 + 1.0 / (duration - t_r)));
        }
    }
}
