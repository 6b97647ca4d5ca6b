//! Zero-moment point (ZMP) on flat ground, with the interaction force at the arm's hook.
//!
//! # Frames and signs
//! World frame `w`: x forward, y left, **z up**; gravity `g_w = (0, 0, -9.81)` m/s^2
//! ([`GRAVITY_W_MPS2`]). The ground is the horizontal plane `z = h` (`h` =
//! [`ZmpConfig::ground_height_m`], 0 by default). "Robot" is everything but the payload (trunk,
//! legs and arm links) with mass `m`, CoM `c` and CoM acceleration `a`. `F` is the force that the
//! payload exerts **on the robot** at the hook `e` (a hanging payload gives `F_z < 0`).
//!
//! # Derivation (moment balance about the ZMP)
//! Newton for the robot: `m a = m g + F + R`, where `R` is the resultant ground reaction.
//! Neglecting the rate of angular momentum about the CoM, the moment balance about a fixed point
//! `p = (p_x, p_y, h)` on the ground reads
//!
//! ```text
//! (c - p) x m a = (c - p) x m g + (e - p) x F + M_R(p)
//! =>      M_R(p) = (c - p) x A - (e - p) x F,        A = m (a - g)
//! ```
//!
//! so the ground reaction is equivalent to the force `A` applied at `c` plus the force `-F`
//! applied at `e`. The ZMP is the point where the horizontal components of `M_R(p)` vanish.
//! Setting `M_R,x = M_R,y = 0` and solving for `p_x`, `p_y`:
//!
//! ```text
//! p_x = (c_x A_z - (c_z - h) A_x - e_x F_z + (e_z - h) F_x) / (A_z - F_z)
//! p_y = (c_y A_z - (c_z - h) A_y - e_y F_z + (e_z - h) F_y) / (A_z - F_z)
//! ```
//!
//! which is the study's formula for `h = 0` (`docs/protocol.md`, "ZMP and support margin"). The
//! denominator `A_z - F_z = R_z` is the **normal load** carried by the ground. Static check:
//! with `a = 0` and a hanging payload of mass `M` (`F = (0, 0, -M g)`),
//! `p_xy = (m c_xy + M e_xy) / (m + M)`: the payload pulls the ZMP towards the hook.
//!
//! # Other external forces
//! A push `P` on the robot at a point `s` (a disturbance, [`ZmpInput::push_force_w_n`]) enters
//! the same way as the hook force: Newton reads `m a = m g + F + P + R`, and the ground reaction
//! is equivalent to `A` at `c`, `-F` at `e` and `-P` at `s`. Leaving it out would make the ZMP
//! disagree with the centre of pressure for as long as the push lasts.
//!
//! # Degenerate case
//! When the normal load is below [`ZmpConfig::min_normal_load_n`] (1 N by default:
//! [`DEFAULT_MIN_NORMAL_LOAD_N`]) — flight, or a "ground" that would have to pull — the ZMP is
//! **undefined** ([`Zmp::xy_w`] returns `None`); it is never NaN or infinite.
//!
//! The same reduction, fed with measured contact forces through [`GroundReaction`], gives the
//! centre of pressure of the feet, which must equal the ZMP for a robot standing still.

use serde::Serialize;

use crate::error::{ensure_finite, ensure_finite_vec, MetricsError, RangeError};

/// Gravity in the world frame (z up), in m/s^2: the study's value (`docs/protocol.md`).
pub const GRAVITY_W_MPS2: [f64; 3] = [0.0, 0.0, -pacc_check::GRAVITY_MPS2];

/// Default minimum normal load (N) below which the ZMP is reported as undefined.
pub const DEFAULT_MIN_NORMAL_LOAD_N: f64 = 1.0;

/// Ground plane and degeneracy threshold of the ZMP computation.
///
/// ```
/// use pacc_metrics::ZmpConfig;
/// let config = ZmpConfig::new(0.0, 1.0)?;
/// assert_eq!(config.min_normal_load_n(), 1.0);
/// assert_eq!(ZmpConfig::default(), config);
/// assert!(ZmpConfig::new(0.0, 0.0).is_err());
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZmpConfig {
    ground_height_m: f64,
    min_normal_load_n: f64,
}

impl ZmpConfig {
    /// Ground plane `z = ground_height_m` (world frame); ZMP undefined when the normal load is
    /// below `min_normal_load_n`.
    ///
    /// # Errors
    /// `ground_height_m` not finite; `min_normal_load_n` not finite or not `> 0`.
    pub fn new(ground_height_m: f64, min_normal_load_n: f64) -> Result<Self, MetricsError> {
        ensure_finite("ground_height_m", ground_height_m)?;
        ensure_finite("min_normal_load_n", min_normal_load_n)?;
        if min_normal_load_n <= 0.0 {
            return Err(MetricsError::OutOfRange(RangeError {
                field: "min_normal_load_n",
                value: min_normal_load_n,
                allowed: "> 0",
            }));
        }
        Ok(Self {
            ground_height_m,
            min_normal_load_n,
        })
    }

    /// Height of the ground plane in the world frame, in m.
    pub fn ground_height_m(&self) -> f64 {
        self.ground_height_m
    }

    /// Normal load (N) below which the ZMP is undefined.
    pub fn min_normal_load_n(&self) -> f64 {
        self.min_normal_load_n
    }
}

impl Default for ZmpConfig {
    /// Ground at `z = 0`, threshold [`DEFAULT_MIN_NORMAL_LOAD_N`].
    fn default() -> Self {
        Self {
            ground_height_m: 0.0,
            min_normal_load_n: DEFAULT_MIN_NORMAL_LOAD_N,
        }
    }
}

/// A zero-moment point (or centre of pressure) on the ground plane; undefined under a vanishing
/// normal load.
///
/// Only this crate constructs it, so a defined point is always finite. Serialised (for logs)
/// as `{"xy_w_m": [x, y] or null, "ground_height_m": h, "normal_load_n": R_z}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Zmp {
    xy_w_m: Option<[f64; 2]>,
    ground_height_m: f64,
    normal_load_n: f64,
}

impl Zmp {
    /// Horizontal position (world x, y) on the ground plane, in m; `None` when undefined.
    pub fn xy_w(&self) -> Option<[f64; 2]> {
        self.xy_w_m
    }

    /// Position in the world frame (`z` = ground height), in m; `None` when undefined.
    pub fn point_w(&self) -> Option<[f64; 3]> {
        self.xy_w_m.map(|[x, y]| [x, y, self.ground_height_m])
    }

    /// Whether the normal load was large enough for the ZMP to be defined.
    pub fn is_defined(&self) -> bool {
        self.xy_w_m.is_some()
    }

    /// Normal load carried by the ground, `R_z = A_z - F_z`, in N (may be negative).
    pub fn normal_load_n(&self) -> f64 {
        self.normal_load_n
    }
}

/// A set of forces acting on the robot, reduced to what their zero-moment point on a horizontal
/// plane needs (resultant force and the moment terms about the world z = 0 plane).
///
/// Adding the feet's contact forces (ground on robot) gives their **centre of pressure**;
/// [`zmp_on_ground`] adds the equivalent system `{A at c, -F at e}` instead.
///
/// ```
/// use pacc_metrics::{GroundReaction, ZmpConfig};
/// let mut reaction = GroundReaction::new();
/// reaction.add_force([0.2, 0.1, 0.0], [0.0, 0.0, 30.0])?;
/// reaction.add_force([-0.2, 0.1, 0.0], [0.0, 0.0, 10.0])?;
/// let cop = reaction.zero_moment_point(&ZmpConfig::default());
/// let [x, y] = cop.xy_w().unwrap();
/// assert!((x - 0.1).abs() < 1e-12 && (y - 0.1).abs() < 1e-12);
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GroundReaction {
    force_w_n: [f64; 3],
    /// `sum(x f_z - z f_x)` and `sum(y f_z - z f_y)`, in N m.
    moment_terms_nm: [f64; 2],
}

impl GroundReaction {
    /// An empty set of forces.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `force_w_n` (N, world frame, acting on the robot) applied at `point_w_m` (m).
    ///
    /// # Errors
    /// A non-finite component; the set is left unchanged.
    pub fn add_force(
        &mut self,
        point_w_m: [f64; 3],
        force_w_n: [f64; 3],
    ) -> Result<(), MetricsError> {
        let [x, y, z] =
            ensure_finite_vec(["point_w_m[0]", "point_w_m[1]", "point_w_m[2]"], point_w_m)?;
        let [fx, fy, fz] =
            ensure_finite_vec(["force_w_n[0]", "force_w_n[1]", "force_w_n[2]"], force_w_n)?;
        self.force_w_n[0] += fx;
        self.force_w_n[1] += fy;
        self.force_w_n[2] += fz;
        self.moment_terms_nm[0] += x * fz - z * fx;
        self.moment_terms_nm[1] += y * fz - z * fy;
        Ok(())
    }

    /// Resultant force, world frame, in N.
    pub fn force_w_n(&self) -> [f64; 3] {
        self.force_w_n
    }

    /// The point on the plane `z = h` about which the horizontal moment of the forces vanishes:
    /// `p_x = (sum(x f_z - (z - h) f_x)) / sum(f_z)`, likewise for `p_y`. Undefined when
    /// `sum(f_z)` is below the configured minimum normal load.
    pub fn zero_moment_point(&self, config: &ZmpConfig) -> Zmp {
        let h = config.ground_height_m;
        let normal_load_n = self.force_w_n[2];
        let xy_w_m = if normal_load_n >= config.min_normal_load_n {
            let x = (self.moment_terms_nm[0] + h * self.force_w_n[0]) / normal_load_n;
            let y = (self.moment_terms_nm[1] + h * self.force_w_n[1]) / normal_load_n;
            // Finite inputs can still overflow; an overflowed point is not a point.
            (x.is_finite() && y.is_finite()).then_some([x, y])
        } else {
            None
        };
        Zmp {
            xy_w_m,
            ground_height_m: h,
            normal_load_n,
        }
    }
}

/// Ground-truth (or estimated) centroidal state of the robot for one ZMP evaluation.
///
/// "Robot" is everything but the payload; the hook force is the force **on the robot**.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZmpInput {
    /// Mass of the robot without the payload, in kg (`> 0`).
    pub robot_mass_kg: f64,
    /// Robot CoM position, world frame, in m.
    pub com_w_m: [f64; 3],
    /// Robot CoM acceleration, world frame, in m/s^2.
    pub com_acc_w_mps2: [f64; 3],
    /// Force exerted by the payload on the robot at the hook, world frame, in N
    /// (hanging payload: negative z).
    pub hook_force_w_n: [f64; 3],
    /// Hook (point of application of the force), world frame, in m.
    pub hook_w_m: [f64; 3],
    /// Any other external force on the robot (a push), world frame, in N; zero when none.
    pub push_force_w_n: [f64; 3],
    /// Point of application of `push_force_w_n`, world frame, in m.
    pub push_point_w_m: [f64; 3],
}

/// ZMP on the ground plane from the robot's centroidal motion and the hook force (see the
/// [module docs](self) for the derivation).
///
/// ```
/// use pacc_metrics::{zmp_on_ground, ZmpConfig, ZmpInput};
/// // 20 kg robot standing still, CoM at the origin; 5 kg payload hanging 0.5 m ahead.
/// let input = ZmpInput {
///     robot_mass_kg: 20.0,
///     com_w_m: [0.0, 0.0, 0.4],
///     com_acc_w_mps2: [0.0; 3],
///     hook_force_w_n: [0.0, 0.0, -5.0 * 9.81],
///     hook_w_m: [0.5, 0.0, 0.4],
///     push_force_w_n: [0.0; 3],
///     push_point_w_m: [0.0; 3],
/// };
/// let zmp = zmp_on_ground(&input, &ZmpConfig::default())?;
/// let [x, y] = zmp.xy_w().expect("loaded ground");
/// assert!((x - 0.1).abs() < 1e-12 && y.abs() < 1e-12); // (20 * 0 + 5 * 0.5) / 25
/// // A 20 N push backwards at the CoM's height, standing still: the feet must push forwards,
/// // and the ground's moment moves the ZMP back by 20 N * 0.4 m / 245 N.
/// let pushed = ZmpInput { push_force_w_n: [-20.0, 0.0, 0.0], push_point_w_m: [0.0, 0.0, 0.4], ..input };
/// let [xp, _] = zmp_on_ground(&pushed, &ZmpConfig::default())?.xy_w().unwrap();
/// assert!((xp - (0.1 - 20.0 * 0.4 / (25.0 * 9.81))).abs() < 1e-9);
/// assert!((zmp.normal_load_n() - 25.0 * 9.81).abs() < 1e-9);
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
///
/// # Errors
/// A non-finite input, or `robot_mass_kg <= 0`. An undefined ZMP (vanishing normal load) is not
/// an error: it is a [`Zmp`] whose [`Zmp::xy_w`] is `None`.
pub fn zmp_on_ground(input: &ZmpInput, config: &ZmpConfig) -> Result<Zmp, MetricsError> {
    let m = ensure_finite("robot_mass_kg", input.robot_mass_kg)?;
    if m <= 0.0 {
        return Err(MetricsError::OutOfRange(RangeError {
            field: "robot_mass_kg",
            value: m,
            allowed: "> 0",
        }));
    }
    let a = ensure_finite_vec(
        [
            "com_acc_w_mps2[0]",
            "com_acc_w_mps2[1]",
            "com_acc_w_mps2[2]",
        ],
        input.com_acc_w_mps2,
    )?;
    let f = ensure_finite_vec(
        [
            "hook_force_w_n[0]",
            "hook_force_w_n[1]",
            "hook_force_w_n[2]",
        ],
        input.hook_force_w_n,
    )?;
    let c = ensure_finite_vec(["com_w_m[0]", "com_w_m[1]", "com_w_m[2]"], input.com_w_m)?;
    let e = ensure_finite_vec(
        ["hook_w_m[0]", "hook_w_m[1]", "hook_w_m[2]"],
        input.hook_w_m,
    )?;

    let inertial_w_n: [f64; 3] = std::array::from_fn(|i| m * (a[i] - GRAVITY_W_MPS2[i]));
    let mut reaction = GroundReaction::new();
    reaction.add_force(c, inertial_w_n)?;
    reaction.add_force(e, f.map(|fi| -fi))?;
    let p = ensure_finite_vec(
        [
            "push_force_w_n[0]",
            "push_force_w_n[1]",
            "push_force_w_n[2]",
        ],
        input.push_force_w_n,
    )?;
    if p != [0.0; 3] {
        let at = ensure_finite_vec(
            [
                "push_point_w_m[0]",
                "push_point_w_m[1]",
                "push_point_w_m[2]",
            ],
            input.push_point_w_m,
        )?;
        reaction.add_force(at, p.map(|pi| -pi))?;
    }
    Ok(reaction.zero_moment_point(config))
}

/// The cart-table ZMP, the stability metric the study's controller code logs: the whole robot
/// (with arm and payload) as one point mass at the trunk's height on a massless table,
///
/// ```text
/// a_xy = sum(f_xy) / m          (the feet's horizontal ground reaction over the total mass)
/// p_xy = c_xy - a_xy * h / g
/// ```
///
/// with `c` the CoM of the whole system (world, m), `h` the trunk's height above the ground,
/// `sum(f_xy)` the horizontal sum of the feet's ground reaction forces (world, N), `m` the total
/// mass (so `a_xy` is the CoM's horizontal acceleration, by Newton) and `g` = 9.81 m/s^2. It has
/// no hook-force term: the payload's mass sits at the trunk's height instead of hanging at the
/// hook. Compare [`zmp_on_ground`] (the robot's CoM and acceleration with the hook force at the
/// hook) and [`GroundReaction::zero_moment_point`] (the centre of pressure).
///
/// ```
/// use pacc_metrics::cart_table_zmp_xy_w;
/// // Standing still: the ground pushes straight up, the point is under the CoM.
/// let p = cart_table_zmp_xy_w([0.1, 0.02], 0.35, [0.0, 0.0, 300.0], 30.0)?;
/// assert!((p[0] - 0.1).abs() < 1e-12 && (p[1] - 0.02).abs() < 1e-12);
/// // A forward push of 30 N (1 m/s^2 on 30 kg) moves it 0.35 / 9.81 m back.
/// let p = cart_table_zmp_xy_w([0.0, 0.0], 0.35, [30.0, 0.0, 300.0], 30.0)?;
/// assert!((p[0] + 0.35 / 9.81).abs() < 1e-12);
/// # Ok::<(), pacc_metrics::MetricsError>(())
/// ```
///
/// # Errors
/// A non-finite input, or `mass_kg <= 0`.
pub fn cart_table_zmp_xy_w(
    com_xy_w_m: [f64; 2],
    height_m: f64,
    ground_force_sum_w_n: [f64; 3],
    mass_kg: f64,
) -> Result<[f64; 2], MetricsError> {
    let m = ensure_finite("mass_kg", mass_kg)?;
    if m <= 0.0 {
        return Err(MetricsError::OutOfRange(RangeError {
            field: "mass_kg",
            value: m,
            allowed: "> 0",
        }));
    }
    let c = ensure_finite_vec(["com_xy_w_m[0]", "com_xy_w_m[1]"], com_xy_w_m)?;
    let h = ensure_finite("height_m", height_m)?;
    let f = ensure_finite_vec(
        [
            "ground_force_sum_w_n[0]",
            "ground_force_sum_w_n[1]",
            "ground_force_sum_w_n[2]",
        ],
        ground_force_sum_w_n,
    )?;
    let g = -GRAVITY_W_MPS2[2];
    Ok([0, 1].map(|i| c[i] - f[i] / m * h / g))
}

#[cfg(test)]
mod tests {
    use super::*;

    const G: f64 = 9.81;

    fn still_robot(com_w_m: [f64; 3]) -> ZmpInput {
        ZmpInput {
            robot_mass_kg: 24.0,
            com_w_m,
            com_acc_w_mps2: [0.0; 3],
            hook_force_w_n: [0.0; 3],
            hook_w_m: [0.0; 3],
            push_force_w_n: [0.0; 3],
            push_point_w_m: [0.0; 3],
        }
    }

    fn xy(input: &ZmpInput, config: &ZmpConfig) -> [f64; 2] {
        zmp_on_ground(input, config).unwrap().xy_w().unwrap()
    }

    fn assert_close(actual: [f64; 2], expected: [f64; 2], tol: f64) {
        for i in 0..2 {
            assert!(
                (actual[i] - expected[i]).abs() <= tol,
                "component {i}: {actual:?} vs {expected:?}"
            );
        }
    }

    #[test]
    fn static_robot_zmp_is_com_projection() {
        let input = still_robot([0.03, -0.02, 0.45]);
        assert_close(xy(&input, &ZmpConfig::default()), [0.03, -0.02], 1e-15);
    }

    #[test]
    fn static_hanging_load_gives_mass_weighted_average_of_com_and_hook() {
        for payload_kg in [1.0, 2.0, 5.0] {
            let m = 24.0;
            let c = [0.02, 0.01, 0.42];
            let e = [0.56, -0.03, 0.40];
            let input = ZmpInput {
                hook_force_w_n: [0.0, 0.0, -payload_kg * G],
                hook_w_m: e,
                ..still_robot(c)
            };
            let expected = [
                (m * c[0] + payload_kg * e[0]) / (m + payload_kg),
                (m * c[1] + payload_kg * e[1]) / (m + payload_kg),
            ];
            let zmp = zmp_on_ground(&input, &ZmpConfig::default()).unwrap();
            assert_close(zmp.xy_w().unwrap(), expected, 1e-12);
            assert!((zmp.normal_load_n() - (m + payload_kg) * G).abs() < 1e-9);
            // The payload pulls the ZMP towards the hook.
            assert!(zmp.xy_w().unwrap()[0] > c[0]);
        }
    }

    #[test]
    fn forward_acceleration_shifts_zmp_back_by_height_times_acc_over_g() {
        let (z, acc) = (0.45, 1.2);
        let input = ZmpInput {
            com_acc_w_mps2: [acc, 0.0, 0.0],
            ..still_robot([0.1, 0.0, z])
        };
        assert_close(
            xy(&input, &ZmpConfig::default()),
            [0.1 - z * acc / G, 0.0],
            1e-12,
        );
        // Lateral acceleration to the left shifts it to the right likewise.
        let input = ZmpInput {
            com_acc_w_mps2: [0.0, acc, 0.0],
            ..still_robot([0.0, 0.0, z])
        };
        assert_close(
            xy(&input, &ZmpConfig::default()),
            [0.0, -z * acc / G],
            1e-12,
        );
    }

    #[test]
    fn horizontal_hook_force_moves_zmp_by_its_moment_arm() {
        // A backward pull of 10 N at 0.4 m height on a still 24 kg robot: the ground must
        // resist a pitching moment of 4 N m -> ZMP moves back by 4 / (24 g).
        let input = ZmpInput {
            hook_force_w_n: [-10.0, 0.0, 0.0],
            hook_w_m: [0.5, 0.0, 0.4],
            ..still_robot([0.0, 0.0, 0.45])
        };
        assert_close(
            xy(&input, &ZmpConfig::default()),
            [-4.0 / (24.0 * G), 0.0],
            1e-12,
        );
    }

    /// A robot with a lateral offset, acceleration and hook force: no symmetry.
    fn asymmetric_input() -> ZmpInput {
        ZmpInput {
            robot_mass_kg: 23.0,
            com_w_m: [0.05, 0.03, 0.4],
            com_acc_w_mps2: [0.3, 0.7, -0.5],
            hook_force_w_n: [2.0, -3.0, -30.0],
            hook_w_m: [0.55, 0.04, 0.38],
            push_force_w_n: [0.0; 3],
            push_point_w_m: [0.0; 3],
        }
    }

    #[test]
    fn mirror_symmetric_inputs_give_mirrored_zmp() {
        let input = asymmetric_input();
        let mirror = |v: [f64; 3]| [v[0], -v[1], v[2]];
        let mirrored = ZmpInput {
            com_w_m: mirror(input.com_w_m),
            com_acc_w_mps2: mirror(input.com_acc_w_mps2),
            hook_force_w_n: mirror(input.hook_force_w_n),
            hook_w_m: mirror(input.hook_w_m),
            ..input
        };
        let p = xy(&input, &ZmpConfig::default());
        let q = xy(&mirrored, &ZmpConfig::default());
        assert_close(q, [p[0], -p[1]], 1e-14);
        // A laterally symmetric case lies on the symmetry plane.
        let symmetric = ZmpInput {
            com_w_m: [0.05, 0.0, 0.4],
            com_acc_w_mps2: [0.3, 0.0, -0.5],
            hook_force_w_n: [2.0, 0.0, -30.0],
            hook_w_m: [0.55, 0.0, 0.38],
            ..input
        };
        assert_eq!(xy(&symmetric, &ZmpConfig::default())[1], 0.0);
    }

    #[test]
    fn ground_height_is_a_pure_vertical_shift() {
        let input = asymmetric_input();
        let h = 0.12;
        let lift = |v: [f64; 3]| [v[0], v[1], v[2] + h];
        let raised = ZmpInput {
            com_w_m: lift(input.com_w_m),
            hook_w_m: lift(input.hook_w_m),
            ..input
        };
        let config = ZmpConfig::new(h, 1.0).unwrap();
        let zmp = zmp_on_ground(&raised, &config).unwrap();
        assert_close(
            zmp.xy_w().unwrap(),
            xy(&input, &ZmpConfig::default()),
            1e-14,
        );
        assert_eq!(zmp.point_w().unwrap()[2], h);
    }

    #[test]
    fn zmp_equals_centre_of_pressure_of_feet_in_static_equilibrium() {
        // Four vertical foot forces and a hanging payload; place the CoM where the moments
        // balance, then the ZMP must coincide with the feet's centre of pressure.
        let feet = [[0.24, 0.13], [0.25, -0.14], [-0.23, 0.12], [-0.22, -0.13]];
        let normal_n = [80.0, 60.0, 55.0, 50.0];
        let payload_n = 2.0 * G;
        let total_n: f64 = normal_n.iter().sum();
        let m = (total_n - payload_n) / G;
        let e = [0.56, 0.02, 0.4];
        let mut cop = GroundReaction::new();
        let mut c = [0.0, 0.0, 0.43];
        for (foot, fz) in feet.iter().zip(normal_n) {
            cop.add_force([foot[0], foot[1], 0.0], [0.0, 0.0, fz])
                .unwrap();
            c[0] += foot[0] * fz;
            c[1] += foot[1] * fz;
        }
        c[0] = (c[0] - payload_n * e[0]) / (m * G);
        c[1] = (c[1] - payload_n * e[1]) / (m * G);
        let input = ZmpInput {
            robot_mass_kg: m,
            com_w_m: c,
            com_acc_w_mps2: [0.0; 3],
            hook_force_w_n: [0.0, 0.0, -payload_n],
            hook_w_m: e,
            push_force_w_n: [0.0; 3],
            push_point_w_m: [0.0; 3],
        };
        let config = ZmpConfig::default();
        let cop = cop.zero_moment_point(&config);
        let zmp = zmp_on_ground(&input, &config).unwrap();
        assert_close(zmp.xy_w().unwrap(), cop.xy_w().unwrap(), 1e-12);
        assert!((zmp.normal_load_n() - total_n).abs() < 1e-9);
    }

    #[test]
    fn zmp_cancels_horizontal_moment_of_the_ground_reaction() {
        // Direct check of the derivation on an arbitrary dynamic case.
        let input = ZmpInput {
            robot_mass_kg: 23.5,
            com_w_m: [0.07, -0.04, 0.41],
            com_acc_w_mps2: [0.8, -0.6, 1.1],
            hook_force_w_n: [3.0, 1.5, -22.0],
            hook_w_m: [0.52, 0.06, 0.37],
            push_force_w_n: [0.0; 3],
            push_point_w_m: [0.0; 3],
        };
        let [px, py] = xy(&input, &ZmpConfig::default());
        let p = [px, py, 0.0];
        let cross = |u: [f64; 3], v: [f64; 3]| {
            [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ]
        };
        let sub = |u: [f64; 3], v: [f64; 3]| [u[0] - v[0], u[1] - v[1], u[2] - v[2]];
        let a_n: [f64; 3] = std::array::from_fn(|i| {
            input.robot_mass_kg * (input.com_acc_w_mps2[i] - GRAVITY_W_MPS2[i])
        });
        let m1 = cross(sub(input.com_w_m, p), a_n);
        let m2 = cross(sub(input.hook_w_m, p), input.hook_force_w_n);
        assert!((m1[0] - m2[0]).abs() < 1e-12);
        assert!((m1[1] - m2[1]).abs() < 1e-12);
    }

    #[test]
    fn vanishing_normal_load_is_undefined_not_nan() {
        // Free fall: A = 0.
        let falling = ZmpInput {
            com_acc_w_mps2: GRAVITY_W_MPS2,
            ..still_robot([0.0, 0.0, 0.4])
        };
        let zmp = zmp_on_ground(&falling, &ZmpConfig::default()).unwrap();
        assert_eq!(zmp.xy_w(), None);
        assert_eq!(zmp.point_w(), None);
        assert!(!zmp.is_defined());
        assert_eq!(zmp.normal_load_n(), 0.0);
        assert_eq!(
            serde_json::to_string(&zmp).unwrap(),
            r#"{"xy_w_m":null,"ground_height_m":0.0,"normal_load_n":0.0}"#
        );
        // Just below and at the threshold.
        let config = ZmpConfig::new(0.0, 1.0).unwrap();
        let m = 24.0;
        let near = |load_n: f64| ZmpInput {
            com_acc_w_mps2: [0.0, 0.0, load_n / m - G],
            ..still_robot([0.0, 0.0, 0.4])
        };
        assert!(!zmp_on_ground(&near(0.999), &config).unwrap().is_defined());
        assert!(zmp_on_ground(&near(1.001), &config).unwrap().is_defined());
        // A "ground" that would have to pull.
        assert!(!zmp_on_ground(&near(-50.0), &config).unwrap().is_defined());
    }

    #[test]
    fn invalid_inputs_are_rejected_with_the_field_name() {
        let bad_mass = ZmpInput {
            robot_mass_kg: 0.0,
            ..still_robot([0.0; 3])
        };
        assert_eq!(
            zmp_on_ground(&bad_mass, &ZmpConfig::default()),
            Err(MetricsError::OutOfRange(RangeError {
                field: "robot_mass_kg",
                value: 0.0,
                allowed: "> 0"
            }))
        );
        let nan_hook = ZmpInput {
            hook_w_m: [0.0, f64::NAN, 0.0],
            ..still_robot([0.0; 3])
        };
        match zmp_on_ground(&nan_hook, &ZmpConfig::default()) {
            Err(MetricsError::NonFinite { field, .. }) => assert_eq!(field, "hook_w_m[1]"),
            other => panic!("unexpected {other:?}"),
        }
        let mut reaction = GroundReaction::new();
        assert!(reaction
            .add_force([0.0; 3], [f64::INFINITY, 0.0, 0.0])
            .is_err());
        assert_eq!(reaction, GroundReaction::new());
        assert!(ZmpConfig::new(f64::NAN, 1.0).is_err());
        assert!(ZmpConfig::new(0.0, -1.0).is_err());
    }
}
