//! Planned foot ground points over the MPC horizon.

use nalgebra::Vector3;

/// Fills `out[k][leg]` with the ground point of each foot during MPC step `k`.
///
/// A leg in stance now keeps its current point `current_w[leg]` until it lifts off; a leg in
/// swing now lands at `swing_target_w[leg]`; every later touchdown in the plan lands at
/// `predict(leg, t_s)`, with `t_s` the time from now of the first step of the new stance
/// (step `k` starts at `0` for `k = 0`, at `first_dt_s + (k - 1) dt_s` for `k >= 1`, matching
/// the contact plan's sampling). During swing steps the point is the coming touchdown (the
/// MPC gives swing legs no force, so only its planned stance matters). `out` and
/// `contact_plan` must have the same length.
pub(crate) fn fill_foot_plan(
    contact_plan: &[[bool; 4]],
    first_dt_s: f64,
    dt_s: f64,
    current_w: &[Vector3<f64>; 4],
    swing_target_w: &[Vector3<f64>; 4],
    mut predict: impl FnMut(usize, f64) -> Vector3<f64>,
    out: &mut [[Vector3<f64>; 4]],
) {
    debug_assert_eq!(contact_plan.len(), out.len());
    let step_start_s = |k: usize| {
        if k == 0 {
            0.0
        } else {
            first_dt_s + (k - 1) as f64 * dt_s
        }
    };
    for leg in 0..4 {
        let in_stance_now = contact_plan.first().is_some_and(|row| row[leg]);
        let mut point = if in_stance_now {
            current_w[leg]
        } else {
            swing_target_w[leg]
        };
        let mut next_touchdown_known = !in_stance_now;
        for k in 0..out.len() {
            if k > 0 && contact_plan[k][leg] && !contact_plan[k - 1][leg] {
                if next_touchdown_known {
                    next_touchdown_known = false;
                } else {
                    point = predict(leg, step_start_s(k));
                }
            }
            // A stance leg that lifts off heads for its next (predicted) touchdown.
            if k > 0 && !contact_plan[k][leg] && contact_plan[k - 1][leg] {
                let touchdown = (k..out.len()).find(|&j| contact_plan[j][leg]);
                if let Some(j) = touchdown {
                    point = predict(leg, step_start_s(j));
                    next_touchdown_known = true;
                }
            }
            out[k][leg] = point;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stance_swing_and_predicted_touchdowns() {
        // Leg 0: stance, lifts off at step 2, lands at step 4. Leg 1: in swing, lands at 1.
        // Legs 2, 3: stance throughout.
        let plan = [
            [true, false, true, true],
            [true, true, true, true],
            [false, true, true, true],
            [false, true, true, true],
            [true, true, true, true],
            [true, true, true, true],
        ];
        let current = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(9.0, 9.0, 9.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(3.0, 0.0, 0.0),
        ];
        let target = [
            Vector3::new(-1.0, -1.0, -1.0),
            Vector3::new(1.0, 1.0, 0.0),
            Vector3::zeros(),
            Vector3::zeros(),
        ];
        let mut calls = Vec::new();
        let mut out = [[Vector3::zeros(); 4]; 6];
        fill_foot_plan(
            &plan,
            0.01,
            0.04,
            &current,
            &target,
            |leg, t| {
                calls.push((leg, t));
                Vector3::new(10.0 * leg as f64 + t, 0.0, 0.0)
            },
            &mut out,
        );
        // Leg 0: current at steps 0, 1; its touchdown at step 4 starts at 0.01 + 3 * 0.04.
        assert_eq!(out[0][0], current[0]);
        assert_eq!(out[1][0], current[0]);
        let td = 0.01 + 3.0 * 0.04;
        for (k, row) in out.iter().enumerate().skip(2) {
            assert!((row[0].x - td).abs() < 1e-12, "step {k}: {}", row[0]);
        }
        // Leg 1: the swing target from step 0 on.
        for row in &out {
            assert_eq!(row[1], target[1]);
        }
        // Legs 2, 3: their current points.
        for row in &out {
            assert_eq!(row[2], current[2]);
            assert_eq!(row[3], current[3]);
        }
        assert_eq!(calls.len(), 1);
    }

    #[test]
    fn second_swing_of_a_swinging_leg_is_predicted() {
        // Swing, land at 1, lift at 3, land at 5.
        let plan = [
            [false; 4], [true; 4], [true; 4], [false; 4], [false; 4], [true; 4],
        ];
        let zero = [Vector3::zeros(); 4];
        let target = [Vector3::new(1.0, 0.0, 0.0); 4];
        let mut out = [[Vector3::zeros(); 4]; 6];
        fill_foot_plan(
            &plan,
            0.02,
            0.02,
            &zero,
            &target,
            |_, t| Vector3::new(100.0 * t, 0.0, 0.0),
            &mut out,
        );
        assert_eq!(out[1][0].x, 1.0);
        assert_eq!(out[2][0].x, 1.0);
        assert!((out[5][0].x - 100.0 * 0.1).abs() < 1e-9);
        assert!((out[3][0].x - 100.0 * 0.1).abs() < 1e-9);
    }
}
