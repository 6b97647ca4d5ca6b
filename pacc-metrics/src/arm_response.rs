//! Linear model of the passive arm shaken by the motion of the trunk it is mounted on:
//! natural frequencies, frequency response, steady-state prediction from a recorded base motion,
//! and the conversion between a joint's spring/damper and its target frequency/damping ratio.
//!
//! # The model
//! The arm's three joints (joint 1 yaw about z, joints 2 and 3 pitch about y) have springs and
//! dampers but no motors. Write `x` (3, rad) for the joint angles minus their values at the
//! carrying equilibrium, the static pose in which the springs hold the arm and payload against
//! gravity with the trunk at rest. For small `x` and small base motion the equations of motion,
//! linearised about that pose, read
//!
//! ```text
//! M x'' + D x' + K x = B_a a(t) + B_t theta(t)
//! ```
//!
//! - `M` (3x3, kg m^2): the arm block of the joint-space mass matrix at the equilibrium,
//!   armature included; symmetric positive definite.
//! - `K` (3x3, N m/rad): the joint springs plus the gradient of the gravity torques with respect
//!   to `x`. The gravity part need not be symmetric once the payload hangs off a chain, so `K`
//!   is taken as given.
//! - `D` (3x3, N m s/rad): the joint dampers (and any other linear velocity term).
//! - `a(t)` (6): the base's acceleration, linear (m/s^2; x, y, z) then angular (rad/s^2; x, y, z),
//!   and `theta(t)` (3, rad): the base's small rotation from its equilibrium attitude (x, y, z).
//!   Together they form the 9 input channels `u = [a; theta]` in the order of
//!   [`InputChannel`].
//! - `B_a` (3x6): minus the arm-to-base block of the mass matrix: accelerating the base pushes
//!   the arm back through inertia (kg m in the linear columns, kg m^2 in the angular ones).
//! - `B_t` (3x3, N m/rad): minus the gradient of the gravity torques on the arm with respect to
//!   the base's rotation: tilting the base turns gravity relative to the arm.
//!
//! The outputs are linear in the same quantities,
//!
//! ```text
//! y = C_x x + C_xdd x'' + C_a a + C_t theta        (m outputs)
//! ```
//!
//! for example the three components of the force at the hook: the payload mass times its
//! acceleration (which depends on `x''` and `a`) together with the change of the gravity
//! direction seen in the base frame (which depends on `theta`). All matrices come from the
//! caller (the simulator side evaluates them at the equilibrium); this module only does the
//! linear algebra and the signal processing.
//!
//! # Frequency domain
//! For an input `u(t) = U e^{i w t}` the steady state is `x(t) = X e^{i w t}` with
//!
//! ```text
//! X = H(w) U,   H(w) = (K - w^2 M + i w D)^-1 [B_a  B_t]                   (3x9)
//! Y = G(w) U,   G(w) = (C_x - w^2 C_xdd) H(w) + [C_a  C_t]                  (m x 9)
//! ```
//!
//! ([`ArmLinearModel::frequency_response`], [`ArmLinearModel::output_response`]). The
//! magnitude of one column of `H` is the transmissibility from that channel to the joints
//! ([`ArmLinearModel::transmissibility`]).
//!
//! # Modes
//! The undamped natural frequencies solve `K v = w^2 M v`, that is, `w^2` are the eigenvalues of
//! `M^-1 K`. They are computed as the eigenvalues of the similar matrix `L^-1 K L^-T`
//! (`M = L L^T`, Cholesky), which is symmetric whenever `K` is. For a slightly non-symmetric `K`
//! an eigenvalue may come with a small imaginary part; only its real part is used. A negative
//! real part means the equilibrium is statically unstable (gravity beats the springs) and is an
//! error. The damping ratio of each mode projects `D` onto the mode shape, see
//! [`ArmLinearModel::modal_damping_ratios`].
//!
//! # Prediction from a recorded base motion
//! [`ArmLinearModel::predict`] takes the 9 input channels sampled at a fixed period, removes each
//! channel's mean, takes the real FFT of every channel, multiplies each frequency bin by `H` and
//! `G` at that bin's frequency and transforms back. Assumptions and their consequences:
//!
//! - Linear: small deviations from the equilibrium; the result is as good as the linearisation.
//! - Steady state: no start-up transient; the system must be stable (positive damping on every
//!   mode) for the steady state to be what a simulation settles into.
//! - Periodic extension: the FFT treats the record as one period of a periodic signal. A record
//!   whose ends do not match is, in effect, a periodic signal with a jump, and its energy leaks
//!   into neighbouring bins; the response near the start of the record also carries the
//!   response to the end of the record (wrap-around). Both matter little when the record is many
//!   times longer than the slowest mode's decay time `1 / (zeta w_n)`, and vanish for a periodic
//!   input sampled over a whole number of periods.
//! - No window: a taper such as Hann would reduce leakage but also change the amplitudes and
//!   therefore the RMS, which is the quantity compared with the simulation; none is applied.
//! - Means: the constant part of the inputs is removed, so `x` and `y` are the oscillations
//!   about their means; the static deflection caused by a mean input is not part of the result.
//! - Nyquist bin: for an even record length the bin at half the sample rate holds a real
//!   alternating sequence; its response is taken as the real part of `H` times it, which is
//!   exactly the sampled steady-state response to a cosine at that frequency.
//!
//! # Example: design one joint for a target, then predict the response to a vertical bounce
//! ```
//! use pacc_metrics::arm_response::*;
//!
//! // Joint 2 alone: 0.35 kg m^2 about its axis, gravity adds 1.2 N m/rad of stiffness.
//! let (k_nm_per_rad, d_nms_per_rad) = impedance_for_target(2.0, 0.15, 0.35, 1.2)?;
//! let (f_hz, zeta) = target_for_impedance(k_nm_per_rad, d_nms_per_rad, 0.35, 1.2)?;
//! assert!((f_hz - 2.0).abs() < 1e-12 && (zeta - 0.15).abs() < 1e-12);
//!
//! // A decoupled arm: joint 2 is driven by the base's vertical acceleration with a gain of
//! // -0.4 kg m (payload mass times its horizontal lever); joints 1 and 3 are left still.
//! let mut arm = ArmMatrices::decoupled(
//!     [0.02, 0.35, 0.05],
//!     [3.0, k_nm_per_rad + 1.2, 4.0],
//!     [0.1, d_nms_per_rad, 0.1],
//! );
//! arm.base_acc_gain[1][InputChannel::AccLinZ.index()] = -0.4;
//! // One output: the joint-2 angular acceleration (C_xdd picks x''[1]).
//! let mut outputs = OutputMatrices::zeros(1);
//! outputs.c_xdd[0][1] = 1.0;
//! let model = ArmLinearModel::new(arm, outputs)?;
//! // Joints 1 and 3 (1.95 and 1.42 Hz) stay apart from joint 2's designed 2 Hz.
//! let f_hz = model.natural_frequencies_hz()?;
//! assert!(f_hz.iter().any(|f| (f - 2.0).abs() < 1e-9));
//!
//! // Trunk bouncing at 2.5 Hz with 1.5 m/s^2 amplitude, 100 Hz samples, 2 s (5 periods).
//! let dt_s = 0.01;
//! let inputs: Vec<[f64; INPUT_CHANNEL_COUNT]> = (0..200)
//!     .map(|i| {
//!         let mut u = [0.0; INPUT_CHANNEL_COUNT];
//!         u[InputChannel::AccLinZ.index()] =
//!             1.5 * (2.0 * std::f64::consts::PI * 2.5 * i as f64 * dt_s).sin();
//!         u
//!     })
//!     .collect();
//! let prediction = model.predict(&inputs, dt_s)?;
//! let gain = model.transmissibility(2.5, InputChannel::AccLinZ)?[1]; // rad per m/s^2
//! let expected_rms_rad = 1.5 * gain / 2.0_f64.sqrt();
//! assert!((prediction.rms_x()[1] - expected_rms_rad).abs() < 1e-9 * expected_rms_rad);
//! # Ok::<(), ArmModelError>(())
//! ```

use std::f64::consts::PI;
use std::fmt;

use nalgebra::{Complex, DMatrix, Matrix3, SMatrix, Vector3};
use realfft::RealFftPlanner;

/// Number of input channels: the base's 6 accelerations then its 3 small rotations.
pub const INPUT_CHANNEL_COUNT: usize = 9;

/// Relative tolerance of the symmetry check on the mass matrix: `|M_ij - M_ji|` may be at most
/// this times the largest `|M_kl|`. The model uses the symmetric part `(M + M^T) / 2`.
pub const MASS_SYMMETRY_TOLERANCE: f64 = 1e-9;

/// Relative size below which a negative stiffness eigenvalue counts as rounding and is taken as
/// zero (a free mode), relative to the largest eigenvalue magnitude.
const EIGENVALUE_ZERO_TOLERANCE: f64 = 1e-10;

/// The dynamic stiffness `Z = K - w^2 M + i w D` counts as singular when its smallest singular
/// value is below this times the largest `|K_rc| + w^2 |M_rc| + |w| |D_rc|`.
const SINGULAR_TOLERANCE: f64 = 1e-12;

/// Complex 3x9 joint response `H(w)`: row = joint, column = input channel.
pub type ArmFrequencyResponse = SMatrix<Complex<f64>, 3, INPUT_CHANNEL_COUNT>;

/// One input channel of the model: `u = [a; theta]`.
///
/// The order is fixed: indices 0-2 are the base's linear acceleration (m/s^2; x, y, z), 3-5 its
/// angular acceleration (rad/s^2; x, y, z), 6-8 its small rotation (rad; about x, y, z). The
/// frame is the one the caller used to fill `B_a` and `B_t`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum InputChannel {
    /// Linear acceleration along x, m/s^2 (index 0).
    AccLinX,
    /// Linear acceleration along y, m/s^2 (index 1).
    AccLinY,
    /// Linear acceleration along z, m/s^2 (index 2).
    AccLinZ,
    /// Angular acceleration about x, rad/s^2 (index 3).
    AccAngX,
    /// Angular acceleration about y, rad/s^2 (index 4).
    AccAngY,
    /// Angular acceleration about z, rad/s^2 (index 5).
    AccAngZ,
    /// Small rotation about x, rad (index 6).
    RotX,
    /// Small rotation about y, rad (index 7).
    RotY,
    /// Small rotation about z, rad (index 8).
    RotZ,
}

impl InputChannel {
    /// All channels in index order.
    pub const ALL: [Self; INPUT_CHANNEL_COUNT] = [
        Self::AccLinX,
        Self::AccLinY,
        Self::AccLinZ,
        Self::AccAngX,
        Self::AccAngY,
        Self::AccAngZ,
        Self::RotX,
        Self::RotY,
        Self::RotZ,
    ];

    /// Position of the channel in an input sample and in the columns of `H` and `G`.
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The channel at `index`, `None` past the last one.
    pub fn from_index(index: usize) -> Option<Self> {
        Self::ALL.get(index).copied()
    }

    /// Name with unit, as used in logs and plots (for example `"acc_lin_z_mps2"`).
    pub const fn name(self) -> &'static str {
        match self {
            Self::AccLinX => "acc_lin_x_mps2",
            Self::AccLinY => "acc_lin_y_mps2",
            Self::AccLinZ => "acc_lin_z_mps2",
            Self::AccAngX => "acc_ang_x_radps2",
            Self::AccAngY => "acc_ang_y_radps2",
            Self::AccAngZ => "acc_ang_z_radps2",
            Self::RotX => "rot_x_rad",
            Self::RotY => "rot_y_rad",
            Self::RotZ => "rot_z_rad",
        }
    }
}

/// Why a model, a design target or an input series was rejected.
///
/// Every message names the field, the value and what was expected.
#[derive(Debug, Clone, PartialEq)]
pub enum ArmModelError {
    /// A value that must be finite is NaN or infinite.
    NonFinite {
        /// Field, with indices (for example `"mass_kgm2[1][2]"`).
        field: String,
        /// The rejected value.
        value: f64,
    },
    /// A finite value lies outside its allowed range.
    OutOfRange {
        /// Field name.
        field: String,
        /// The rejected value.
        value: f64,
        /// The allowed range, human readable.
        expected: &'static str,
    },
    /// A matrix that must be symmetric is not (beyond [`MASS_SYMMETRY_TOLERANCE`]).
    NotSymmetric {
        /// Field name.
        field: &'static str,
        /// Row of the first offending entry.
        row: usize,
        /// Column of the first offending entry.
        col: usize,
        /// Entry `[row][col]`.
        value: f64,
        /// Entry `[col][row]`.
        transposed: f64,
    },
    /// A matrix that must be positive definite is not.
    NotPositiveDefinite {
        /// Field name.
        field: &'static str,
        /// Smallest eigenvalue of the matrix's symmetric part.
        min_eigenvalue: f64,
    },
    /// An output matrix has a different number of rows than `c_x`.
    DimensionMismatch {
        /// Field name.
        field: &'static str,
        /// Number of rows given.
        rows: usize,
        /// Number of rows expected (those of `c_x`).
        expected_rows: usize,
    },
    /// A time series is too short.
    TooFewSamples {
        /// Field name.
        field: &'static str,
        /// Number of samples given.
        count: usize,
        /// Minimum number of samples.
        minimum: usize,
    },
    /// A single-joint target frequency needs a negative spring: gravity alone already makes the
    /// joint stiffer than the target.
    TargetNeedsNegativeStiffness {
        /// The target frequency, Hz.
        frequency_hz: f64,
        /// The joint's inertia, kg m^2.
        inertia_kgm2: f64,
        /// The gravity part of the joint's stiffness, N m/rad.
        gravity_stiffness_nm_per_rad: f64,
        /// The spring stiffness the target would need, N m/rad (negative).
        stiffness_nm_per_rad: f64,
    },
    /// The dynamic stiffness `K - w^2 M + i w D` is singular at this frequency (an undamped
    /// resonance, or a free mode at 0 Hz).
    SingularAtFrequency {
        /// The frequency, Hz.
        frequency_hz: f64,
    },
    /// An eigenvalue of `M^-1 K` has a negative real part: the equilibrium is statically
    /// unstable.
    StaticallyUnstable {
        /// Mode number, 0 for the lowest eigenvalue.
        mode: usize,
        /// Real part of the eigenvalue, rad^2/s^2.
        eigenvalue_rad2_per_s2: f64,
    },
}

impl fmt::Display for ArmModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NonFinite { field, value } => {
                write!(
                    f,
                    "{field} = {value} is not finite (expected: a finite number)"
                )
            }
            Self::OutOfRange {
                field,
                value,
                expected,
            } => write!(
                f,
                "{field} = {value} is out of range (expected: {expected})"
            ),
            Self::NotSymmetric {
                field,
                row,
                col,
                value,
                transposed,
            } => write!(
                f,
                "{field}[{row}][{col}] = {value} differs from {field}[{col}][{row}] = {transposed} \
                 (expected: a symmetric matrix, entries equal within {MASS_SYMMETRY_TOLERANCE:e} \
                 of the largest entry)"
            ),
            Self::NotPositiveDefinite {
                field,
                min_eigenvalue,
            } => write!(
                f,
                "{field} has smallest eigenvalue {min_eigenvalue} (expected: positive definite, \
                 all eigenvalues > 0)"
            ),
            Self::DimensionMismatch {
                field,
                rows,
                expected_rows,
            } => write!(
                f,
                "{field} has {rows} rows (expected: {expected_rows}, the rows of c_x)"
            ),
            Self::TooFewSamples {
                field,
                count,
                minimum,
            } => write!(
                f,
                "{field} has {count} samples (expected: at least {minimum})"
            ),
            Self::TargetNeedsNegativeStiffness {
                frequency_hz,
                inertia_kgm2,
                gravity_stiffness_nm_per_rad,
                stiffness_nm_per_rad,
            } => {
                let min_hz = (gravity_stiffness_nm_per_rad / inertia_kgm2).sqrt() / (2.0 * PI);
                write!(
                    f,
                    "target frequency_hz = {frequency_hz} with inertia_kgm2 = {inertia_kgm2} and \
                     gravity_stiffness_nm_per_rad = {gravity_stiffness_nm_per_rad} needs \
                     stiffness_nm_per_rad = {stiffness_nm_per_rad} (expected: a spring >= 0, \
                     i.e. frequency_hz >= {min_hz})"
                )
            }
            Self::SingularAtFrequency { frequency_hz } => write!(
                f,
                "K - w^2 M + i w D is singular at frequency_hz = {frequency_hz} (expected: a \
                 frequency away from an undamped resonance and, at 0 Hz, no free mode)"
            ),
            Self::StaticallyUnstable {
                mode,
                eigenvalue_rad2_per_s2,
            } => write!(
                f,
                "eigenvalue {mode} of M^-1 K = {eigenvalue_rad2_per_s2} rad^2/s^2 is negative \
                 (expected: >= 0; the equilibrium is statically unstable)"
            ),
        }
    }
}

impl std::error::Error for ArmModelError {}

/// The arm's matrices at the carrying equilibrium: `M x'' + D x' + K x = B_a a + B_t theta`.
///
/// Row-major: `mass_kgm2[r][c]` is `M_rc`; rows are the joints 1, 2, 3.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmMatrices {
    /// `M`, kg m^2: the arm block of the mass matrix, armature included. Symmetric positive
    /// definite.
    pub mass_kgm2: [[f64; 3]; 3],
    /// `K`, N m/rad: springs plus the gravity-torque gradient; need not be symmetric.
    pub stiffness_nm_per_rad: [[f64; 3]; 3],
    /// `D`, N m s/rad: the dampers.
    pub damping_nms_per_rad: [[f64; 3]; 3],
    /// `B_a` (3x6): minus the arm-to-base block of the mass matrix; columns are the channels
    /// 0-5 of [`InputChannel`]; kg m (N m per m/s^2) for the linear columns, kg m^2
    /// (N m per rad/s^2) for the angular ones.
    pub base_acc_gain: [[f64; 6]; 3],
    /// `B_t` (3x3), N m/rad: minus the gradient of the arm's gravity torques with respect to the
    /// base rotation; columns are the channels 6-8 of [`InputChannel`].
    pub base_rot_gain_nm_per_rad: [[f64; 3]; 3],
}

impl ArmMatrices {
    /// Three uncoupled joints: diagonal `M`, `K` and `D` from the given diagonals, zero `B_a`
    /// and `B_t` (to be filled by the caller).
    pub fn decoupled(
        inertia_kgm2: [f64; 3],
        stiffness_nm_per_rad: [f64; 3],
        damping_nms_per_rad: [f64; 3],
    ) -> Self {
        let diag = |v: [f64; 3]| {
            let mut m = [[0.0; 3]; 3];
            for (i, row) in m.iter_mut().enumerate() {
                row[i] = v[i];
            }
            m
        };
        Self {
            mass_kgm2: diag(inertia_kgm2),
            stiffness_nm_per_rad: diag(stiffness_nm_per_rad),
            damping_nms_per_rad: diag(damping_nms_per_rad),
            base_acc_gain: [[0.0; 6]; 3],
            base_rot_gain_nm_per_rad: [[0.0; 3]; 3],
        }
    }
}

/// The output map `y = C_x x + C_xdd x'' + C_a a + C_t theta`, one row per output; all four
/// matrices have the same number of rows (possibly zero). Units are the caller's: an output in
/// newtons has `C_x` in N/rad, `C_xdd` in N s^2/rad, `C_a` in kg (and kg m for the angular
/// columns), `C_t` in N/rad.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct OutputMatrices {
    /// `C_x` (m x 3): per unit joint deviation.
    pub c_x: Vec<[f64; 3]>,
    /// `C_xdd` (m x 3): per unit joint acceleration.
    pub c_xdd: Vec<[f64; 3]>,
    /// `C_a` (m x 6): per unit base acceleration (channels 0-5).
    pub c_a: Vec<[f64; 6]>,
    /// `C_t` (m x 3): per unit base rotation (channels 6-8).
    pub c_t: Vec<[f64; 3]>,
}

impl OutputMatrices {
    /// No outputs (m = 0): only the joint response is of interest.
    pub fn none() -> Self {
        Self::default()
    }

    /// `outputs` outputs with all-zero matrices, to be filled.
    pub fn zeros(outputs: usize) -> Self {
        Self {
            c_x: vec![[0.0; 3]; outputs],
            c_xdd: vec![[0.0; 3]; outputs],
            c_a: vec![[0.0; 6]; outputs],
            c_t: vec![[0.0; 3]; outputs],
        }
    }

    /// Number of outputs `m` (the rows of `c_x`).
    pub fn len(&self) -> usize {
        self.c_x.len()
    }

    /// Whether there are no outputs.
    pub fn is_empty(&self) -> bool {
        self.c_x.is_empty()
    }
}

/// A validated linear model of the passive arm under base excitation; see the [module
/// documentation](self) for the equations.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmLinearModel {
    arm: ArmMatrices,
    outputs: OutputMatrices,
    /// Symmetric part of `M`.
    m: Matrix3<f64>,
    k: Matrix3<f64>,
    d: Matrix3<f64>,
    /// Lower Cholesky factor of `m`.
    l: Matrix3<f64>,
    /// `[B_a B_t]`.
    b: SMatrix<f64, 3, INPUT_CHANNEL_COUNT>,
    /// `C_x` (m x 3).
    c_x: DMatrix<f64>,
    /// `C_xdd` (m x 3).
    c_xdd: DMatrix<f64>,
    /// `[C_a C_t]` (m x 9).
    c_u: DMatrix<f64>,
}

impl ArmLinearModel {
    /// Validates the matrices and builds the model.
    ///
    /// # Errors
    /// - [`ArmModelError::NonFinite`] for any NaN or infinite entry (checked first, the field
    ///   named with its indices);
    /// - [`ArmModelError::NotSymmetric`] if `M` is not symmetric within
    ///   [`MASS_SYMMETRY_TOLERANCE`], [`ArmModelError::NotPositiveDefinite`] if it is not
    ///   positive definite;
    /// - [`ArmModelError::DimensionMismatch`] if `c_xdd`, `c_a` or `c_t` has a different number
    ///   of rows than `c_x`.
    pub fn new(arm: ArmMatrices, outputs: OutputMatrices) -> Result<Self, ArmModelError> {
        check_finite_rows("mass_kgm2", &arm.mass_kgm2)?;
        check_finite_rows("stiffness_nm_per_rad", &arm.stiffness_nm_per_rad)?;
        check_finite_rows("damping_nms_per_rad", &arm.damping_nms_per_rad)?;
        check_finite_rows("base_acc_gain", &arm.base_acc_gain)?;
        check_finite_rows("base_rot_gain_nm_per_rad", &arm.base_rot_gain_nm_per_rad)?;
        check_finite_rows("c_x", &outputs.c_x)?;
        check_finite_rows("c_xdd", &outputs.c_xdd)?;
        check_finite_rows("c_a", &outputs.c_a)?;
        check_finite_rows("c_t", &outputs.c_t)?;

        let m_given = matrix3(&arm.mass_kgm2);
        let scale = m_given.amax();
        for r in 0..3 {
            for c in (r + 1)..3 {
                let (v, t) = (m_given[(r, c)], m_given[(c, r)]);
                if (v - t).abs() > MASS_SYMMETRY_TOLERANCE * scale {
                    return Err(ArmModelError::NotSymmetric {
                        field: "mass_kgm2",
                        row: r,
                        col: c,
                        value: v,
                        transposed: t,
                    });
                }
            }
        }
        let m = (m_given + m_given.transpose()) * 0.5;
        let min_eigenvalue = m.symmetric_eigenvalues().min();
        let not_pd = ArmModelError::NotPositiveDefinite {
            field: "mass_kgm2",
            min_eigenvalue,
        };
        if min_eigenvalue.is_nan() || min_eigenvalue <= 0.0 {
            return Err(not_pd);
        }
        let l = m.cholesky().ok_or(not_pd)?.l();

        let rows = outputs.c_x.len();
        for (field, n) in [
            ("c_xdd", outputs.c_xdd.len()),
            ("c_a", outputs.c_a.len()),
            ("c_t", outputs.c_t.len()),
        ] {
            if n != rows {
                return Err(ArmModelError::DimensionMismatch {
                    field,
                    rows: n,
                    expected_rows: rows,
                });
            }
        }

        let b = SMatrix::<f64, 3, INPUT_CHANNEL_COUNT>::from_fn(|r, c| {
            if c < 6 {
                arm.base_acc_gain[r][c]
            } else {
                arm.base_rot_gain_nm_per_rad[r][c - 6]
            }
        });
        let c_x = DMatrix::from_fn(rows, 3, |r, c| outputs.c_x[r][c]);
        let c_xdd = DMatrix::from_fn(rows, 3, |r, c| outputs.c_xdd[r][c]);
        let c_u = DMatrix::from_fn(rows, INPUT_CHANNEL_COUNT, |r, c| {
            if c < 6 {
                outputs.c_a[r][c]
            } else {
                outputs.c_t[r][c - 6]
            }
        });
        Ok(Self {
            k: matrix3(&arm.stiffness_nm_per_rad),
            d: matrix3(&arm.damping_nms_per_rad),
            arm,
            outputs,
            m,
            l,
            b,
            c_x,
            c_xdd,
            c_u,
        })
    }

    /// The arm matrices as given.
    pub fn arm(&self) -> &ArmMatrices {
        &self.arm
    }

    /// The output matrices as given.
    pub fn outputs(&self) -> &OutputMatrices {
        &self.outputs
    }

    /// Number of outputs `m`.
    pub fn output_count(&self) -> usize {
        self.c_x.nrows()
    }

    /// `L^-1 X L^-T` for `M = L L^T`: the mass-normalised form of `X`, similar to `M^-1 X`.
    fn mass_normalised(&self, x: &Matrix3<f64>) -> Matrix3<f64> {
        let y = self
            .l
            .solve_lower_triangular(x)
            .expect("the Cholesky factor of a positive definite matrix is invertible");
        self.l
            .solve_lower_triangular(&y.transpose())
            .expect("the Cholesky factor of a positive definite matrix is invertible")
            .transpose()
    }

    /// Real parts of the eigenvalues of `M^-1 K` (rad^2/s^2), ascending; a tiny negative value
    /// from rounding is returned as zero.
    fn stiffness_eigenvalues(&self) -> Result<[f64; 3], ArmModelError> {
        let a = self.mass_normalised(&self.k);
        let eig = a.complex_eigenvalues();
        let mut lambda = [eig[0].re, eig[1].re, eig[2].re];
        lambda.sort_by(f64::total_cmp);
        let scale = lambda.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        for (mode, value) in lambda.iter_mut().enumerate() {
            if !value.is_finite() {
                return Err(ArmModelError::NonFinite {
                    field: format!("eigenvalue {mode} of M^-1 K"),
                    value: *value,
                });
            }
            if *value < 0.0 {
                if -*value <= EIGENVALUE_ZERO_TOLERANCE * scale {
                    *value = 0.0;
                } else {
                    return Err(ArmModelError::StaticallyUnstable {
                        mode,
                        eigenvalue_rad2_per_s2: *value,
                    });
                }
            }
        }
        Ok(lambda)
    }

    /// The undamped natural frequencies of the coupled 3-DoF arm, Hz, ascending:
    /// `sqrt(lambda_i) / (2 pi)` for the eigenvalues `lambda_i` of `M^-1 K` (the generalised
    /// problem `K v = w^2 M v`). For a slightly non-symmetric `K` only the real part of each
    /// eigenvalue is used. A free mode (zero stiffness) has 0 Hz.
    ///
    /// # Errors
    /// [`ArmModelError::StaticallyUnstable`] if an eigenvalue has a negative real part (beyond
    /// rounding).
    pub fn natural_frequencies_hz(&self) -> Result<[f64; 3], ArmModelError> {
        Ok(self.stiffness_eigenvalues()?.map(|l| l.sqrt() / (2.0 * PI)))
    }

    /// The damping ratio of each mode, in the order of
    /// [`natural_frequencies_hz`](Self::natural_frequencies_hz):
    /// `zeta_i = (v_i^T D v_i) / (2 w_i v_i^T M v_i)` with the mode shape `v_i`.
    ///
    /// The mode shapes are the eigenvectors of the symmetric part of `L^-1 K L^-T`
    /// (`M = L L^T`), that is, the exact undamped modes when `K` is symmetric. The ratio is
    /// exact when `D` does not couple the modes (decoupled joints, or Rayleigh damping
    /// `D = alpha M + beta K`); otherwise it is the usual approximation that neglects the
    /// modal cross-damping terms. With two equal frequencies the mode shapes within that pair
    /// are not unique, nor then are their ratios.
    ///
    /// `None` for a mode of 0 Hz, whose damping ratio is undefined.
    ///
    /// # Errors
    /// As [`natural_frequencies_hz`](Self::natural_frequencies_hz).
    pub fn modal_damping_ratios(&self) -> Result<[Option<f64>; 3], ArmModelError> {
        let frequencies_hz = self.natural_frequencies_hz()?;
        let a = self.mass_normalised(&self.k);
        let d = self.mass_normalised(&self.d);
        let eigen = ((a + a.transpose()) * 0.5).symmetric_eigen();
        let mut order = [0, 1, 2];
        order.sort_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]));
        let mut ratios = [None; 3];
        for (mode, &column) in order.iter().enumerate() {
            let omega = 2.0 * PI * frequencies_hz[mode];
            if omega > 0.0 {
                let v: Vector3<f64> = eigen.eigenvectors.column(column).into_owned();
                ratios[mode] = Some(v.dot(&(d * v)) / (2.0 * omega * v.norm_squared()));
            }
        }
        Ok(ratios)
    }

    /// `H` at angular frequency `omega`, `None` when the dynamic stiffness is singular.
    fn response_at_omega(&self, omega: f64) -> Option<ArmFrequencyResponse> {
        let z = Matrix3::from_fn(|r, c| {
            Complex::new(
                self.k[(r, c)] - omega * omega * self.m[(r, c)],
                omega * self.d[(r, c)],
            )
        });
        // Singular when the smallest singular value is lost in the rounding of the terms.
        let scale = Matrix3::from_fn(|r, c| {
            self.k[(r, c)].abs()
                + omega * omega * self.m[(r, c)].abs()
                + omega.abs() * self.d[(r, c)].abs()
        })
        .max();
        let sigma_min = z.singular_values().min();
        if !sigma_min.is_finite() || sigma_min <= SINGULAR_TOLERANCE * scale {
            return None;
        }
        let b = self.b.map(|v| Complex::new(v, 0.0));
        z.lu().solve(&b)
    }

    fn checked_response(&self, f_hz: f64) -> Result<ArmFrequencyResponse, ArmModelError> {
        if !f_hz.is_finite() {
            return Err(ArmModelError::NonFinite {
                field: "f_hz".into(),
                value: f_hz,
            });
        }
        self.response_at_omega(2.0 * PI * f_hz)
            .ok_or(ArmModelError::SingularAtFrequency { frequency_hz: f_hz })
    }

    /// The joint response `H(w) = (K - w^2 M + i w D)^-1 [B_a B_t]` at `f_hz` (`w = 2 pi f`):
    /// row `j`, column `c` is the complex amplitude of `x_j` (rad) per unit amplitude of input
    /// channel `c` ([`InputChannel::index`]). A negative frequency gives the complex conjugate.
    ///
    /// # Errors
    /// [`ArmModelError::NonFinite`] for a non-finite `f_hz`;
    /// [`ArmModelError::SingularAtFrequency`] at an undamped resonance or, at 0 Hz, with a free
    /// mode.
    pub fn frequency_response(&self, f_hz: f64) -> Result<ArmFrequencyResponse, ArmModelError> {
        self.checked_response(f_hz)
    }

    /// The output response `G(w) = (C_x - w^2 C_xdd) H(w) + [C_a C_t]` at `f_hz` (m x 9): the
    /// complex amplitude of each output per unit amplitude of each input channel.
    ///
    /// # Errors
    /// As [`frequency_response`](Self::frequency_response).
    pub fn output_response(&self, f_hz: f64) -> Result<DMatrix<Complex<f64>>, ArmModelError> {
        let h = self.checked_response(f_hz)?;
        let omega = 2.0 * PI * f_hz;
        let c_state = (&self.c_x - &self.c_xdd * (omega * omega)).map(|v| Complex::new(v, 0.0));
        let g = c_state * h;
        Ok(DMatrix::from_fn(g.nrows(), INPUT_CHANNEL_COUNT, |r, c| {
            g[(r, c)] + self.c_u[(r, c)]
        }))
    }

    /// `|H_j,c(w)|` for the three joints `j` and one input channel `c`: joint amplitude (rad)
    /// per unit input amplitude (m/s^2, rad/s^2 or rad), for transmissibility curves.
    ///
    /// # Errors
    /// As [`frequency_response`](Self::frequency_response).
    pub fn transmissibility(
        &self,
        f_hz: f64,
        input_channel: InputChannel,
    ) -> Result<[f64; 3], ArmModelError> {
        let h = self.checked_response(f_hz)?;
        Ok(std::array::from_fn(|j| {
            h[(j, input_channel.index())].norm()
        }))
    }

    /// `|G_i,c(w)|` for every output `i` and one input channel `c`: output amplitude per unit
    /// input amplitude.
    ///
    /// # Errors
    /// As [`frequency_response`](Self::frequency_response).
    pub fn output_transmissibility(
        &self,
        f_hz: f64,
        input_channel: InputChannel,
    ) -> Result<Vec<f64>, ArmModelError> {
        let g = self.output_response(f_hz)?;
        Ok(g.column(input_channel.index())
            .iter()
            .map(|v| v.norm())
            .collect())
    }

    /// The steady-state response to a recorded base motion, by FFT (see the [module
    /// documentation](self) for the assumptions: linear, steady state, periodic extension,
    /// means removed, no window).
    ///
    /// `inputs[n]` is the sample at time `n * sample_period_s`, its channels in the order of
    /// [`InputChannel`]. Any length of at least 2 works; the FFT is fastest for lengths with
    /// small prime factors.
    ///
    /// # Errors
    /// - [`ArmModelError::TooFewSamples`] for fewer than 2 samples;
    /// - [`ArmModelError::NonFinite`] / [`ArmModelError::OutOfRange`] for a sample period that
    ///   is not a finite number > 0, [`ArmModelError::NonFinite`] for a non-finite input
    ///   (named `inputs[n][c]`);
    /// - [`ArmModelError::SingularAtFrequency`] if a bin falls on an undamped resonance.
    pub fn predict(
        &self,
        inputs: &[[f64; INPUT_CHANNEL_COUNT]],
        sample_period_s: f64,
    ) -> Result<Prediction, ArmModelError> {
        let n = inputs.len();
        if n < 2 {
            return Err(ArmModelError::TooFewSamples {
                field: "inputs",
                count: n,
                minimum: 2,
            });
        }
        if !sample_period_s.is_finite() {
            return Err(ArmModelError::NonFinite {
                field: "sample_period_s".into(),
                value: sample_period_s,
            });
        }
        if sample_period_s <= 0.0 {
            return Err(ArmModelError::OutOfRange {
                field: "sample_period_s".into(),
                value: sample_period_s,
                expected: "> 0",
            });
        }
        for (i, sample) in inputs.iter().enumerate() {
            for (c, &value) in sample.iter().enumerate() {
                if !value.is_finite() {
                    return Err(ArmModelError::NonFinite {
                        field: format!("inputs[{i}][{c}]"),
                        value,
                    });
                }
            }
        }

        let mut planner = RealFftPlanner::<f64>::new();
        let forward = planner.plan_fft_forward(n);
        let inverse = planner.plan_fft_inverse(n);
        let bins = n / 2 + 1;
        let mut buffer = forward.make_input_vec();
        let mut input_spectra = vec![vec![Complex::new(0.0, 0.0); bins]; INPUT_CHANNEL_COUNT];
        for (c, spectrum) in input_spectra.iter_mut().enumerate() {
            let mean = inputs.iter().map(|u| u[c]).sum::<f64>() / n as f64;
            for (slot, u) in buffer.iter_mut().zip(inputs) {
                *slot = u[c] - mean;
            }
            forward
                .process(&mut buffer, spectrum)
                .expect("buffer lengths come from the plan");
        }

        let outputs = self.output_count();
        let mut x_spectra = vec![vec![Complex::new(0.0, 0.0); bins]; 3];
        let mut y_spectra = vec![vec![Complex::new(0.0, 0.0); bins]; outputs];
        let record_s = n as f64 * sample_period_s;
        // Bin 0 (the mean) stays zero.
        for k in 1..bins {
            let f_hz = k as f64 / record_s;
            let omega = 2.0 * PI * f_hz;
            let h = self
                .response_at_omega(omega)
                .ok_or(ArmModelError::SingularAtFrequency { frequency_hz: f_hz })?;
            let u: SMatrix<Complex<f64>, INPUT_CHANNEL_COUNT, 1> =
                SMatrix::from_fn(|c, _| input_spectra[c][k]);
            let x = h * u;
            let nyquist = n.is_multiple_of(2) && k == bins - 1;
            for j in 0..3 {
                x_spectra[j][k] = if nyquist {
                    Complex::new(x[j].re, 0.0)
                } else {
                    x[j]
                };
            }
            for (i, y_spectrum) in y_spectra.iter_mut().enumerate() {
                let mut y = Complex::new(0.0, 0.0);
                for j in 0..3 {
                    y += x[j] * (self.c_x[(i, j)] - omega * omega * self.c_xdd[(i, j)]);
                }
                for c in 0..INPUT_CHANNEL_COUNT {
                    y += u[c] * self.c_u[(i, c)];
                }
                y_spectrum[k] = if nyquist { Complex::new(y.re, 0.0) } else { y };
            }
        }

        let mut series = inverse.make_output_vec();
        let scale = 1.0 / n as f64;
        let mut x_rad = vec![[0.0; 3]; n];
        for (j, spectrum) in x_spectra.iter_mut().enumerate() {
            inverse
                .process(spectrum, &mut series)
                .expect("bins 0 and Nyquist are real, lengths come from the plan");
            for (x, v) in x_rad.iter_mut().zip(&series) {
                x[j] = v * scale;
            }
        }
        let mut y = vec![vec![0.0; outputs]; n];
        for (i, spectrum) in y_spectra.iter_mut().enumerate() {
            inverse
                .process(spectrum, &mut series)
                .expect("bins 0 and Nyquist are real, lengths come from the plan");
            for (row, v) in y.iter_mut().zip(&series) {
                row[i] = v * scale;
            }
        }
        Ok(Prediction {
            sample_period_s,
            x_rad,
            y,
            outputs,
        })
    }
}

/// The predicted steady-state oscillation of the joints and outputs about their means, at the
/// input's sample times.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    sample_period_s: f64,
    x_rad: Vec<[f64; 3]>,
    y: Vec<Vec<f64>>,
    outputs: usize,
}

impl Prediction {
    /// The sample period of the input and of the prediction, s.
    pub fn sample_period_s(&self) -> f64 {
        self.sample_period_s
    }

    /// Number of samples (that of the input).
    pub fn len(&self) -> usize {
        self.x_rad.len()
    }

    /// Whether there are no samples (never, for a prediction that was made).
    pub fn is_empty(&self) -> bool {
        self.x_rad.is_empty()
    }

    /// Joint deviations `x` (rad) per sample.
    pub fn x_rad(&self) -> &[[f64; 3]] {
        &self.x_rad
    }

    /// Outputs `y` per sample, `output_count()` values each, in the caller's units.
    pub fn y(&self) -> &[Vec<f64>] {
        &self.y
    }

    /// Number of outputs `m`.
    pub fn output_count(&self) -> usize {
        self.outputs
    }

    /// RMS about the mean of each joint deviation, rad.
    pub fn rms_x(&self) -> [f64; 3] {
        std::array::from_fn(|j| rms_about_mean(self.x_rad.iter().map(|x| x[j])))
    }

    /// RMS about the mean of each output.
    pub fn rms_y(&self) -> Vec<f64> {
        (0..self.outputs)
            .map(|i| rms_about_mean(self.y.iter().map(|y| y[i])))
            .collect()
    }
}

/// The undamped natural frequency of one joint held alone (the others locked), Hz:
/// `sqrt(k_total / I) / (2 pi)`, where `k_total` is the spring plus the gravity stiffness.
///
/// # Errors
/// [`ArmModelError::NonFinite`] / [`ArmModelError::OutOfRange`] unless `inertia_kgm2 > 0` and
/// `stiffness_total_nm_per_rad >= 0` (a negative total stiffness is statically unstable).
pub fn single_joint_frequency_hz(
    inertia_kgm2: f64,
    stiffness_total_nm_per_rad: f64,
) -> Result<f64, ArmModelError> {
    check_scalar("inertia_kgm2", inertia_kgm2, |v| v > 0.0, "> 0")?;
    check_scalar(
        "stiffness_total_nm_per_rad",
        stiffness_total_nm_per_rad,
        |v| v >= 0.0,
        ">= 0 (a negative total stiffness is statically unstable)",
    )?;
    Ok((stiffness_total_nm_per_rad / inertia_kgm2).sqrt() / (2.0 * PI))
}

/// The spring and damper that give one joint held alone a target natural frequency and damping
/// ratio: with `w = 2 pi frequency_hz`,
///
/// ```text
/// k = w^2 I - k_grav        d = 2 zeta w I
/// ```
///
/// `gravity_stiffness_nm_per_rad` (`k_grav`) is the gravity part of the joint's stiffness about
/// the equilibrium, positive when gravity pulls the joint back (a hanging load), negative when it
/// pushes it away (a load held above the joint), so that the total stiffness is `k + k_grav`.
/// Returns `(k_nm_per_rad, d_nms_per_rad)`.
///
/// # Errors
/// - [`ArmModelError::NonFinite`] / [`ArmModelError::OutOfRange`] unless `frequency_hz > 0`,
///   `damping_ratio >= 0`, `inertia_kgm2 > 0` and `gravity_stiffness_nm_per_rad` is finite;
/// - [`ArmModelError::TargetNeedsNegativeStiffness`] if `k` would be negative: gravity alone
///   makes the joint stiffer than the target.
pub fn impedance_for_target(
    frequency_hz: f64,
    damping_ratio: f64,
    inertia_kgm2: f64,
    gravity_stiffness_nm_per_rad: f64,
) -> Result<(f64, f64), ArmModelError> {
    check_scalar("frequency_hz", frequency_hz, |v| v > 0.0, "> 0")?;
    check_scalar("damping_ratio", damping_ratio, |v| v >= 0.0, ">= 0")?;
    check_joint(inertia_kgm2, gravity_stiffness_nm_per_rad)?;
    let omega = 2.0 * PI * frequency_hz;
    let k = omega * omega * inertia_kgm2 - gravity_stiffness_nm_per_rad;
    if k < 0.0 {
        return Err(ArmModelError::TargetNeedsNegativeStiffness {
            frequency_hz,
            inertia_kgm2,
            gravity_stiffness_nm_per_rad,
            stiffness_nm_per_rad: k,
        });
    }
    Ok((k, 2.0 * damping_ratio * omega * inertia_kgm2))
}

/// The natural frequency and damping ratio of one joint held alone, from its spring, damper,
/// inertia and gravity stiffness (the inverse of [`impedance_for_target`]): with
/// `w = sqrt((k + k_grav) / I)`, returns `(w / (2 pi), d / (2 w I))`.
///
/// # Errors
/// [`ArmModelError::NonFinite`] / [`ArmModelError::OutOfRange`] unless `k_nm_per_rad >= 0`,
/// `d_nms_per_rad >= 0`, `inertia_kgm2 > 0` and the total stiffness `k + k_grav > 0` (the
/// damping ratio of a joint without stiffness is undefined; a negative total is statically
/// unstable).
pub fn target_for_impedance(
    k_nm_per_rad: f64,
    d_nms_per_rad: f64,
    inertia_kgm2: f64,
    gravity_stiffness_nm_per_rad: f64,
) -> Result<(f64, f64), ArmModelError> {
    check_scalar("k_nm_per_rad", k_nm_per_rad, |v| v >= 0.0, ">= 0")?;
    check_scalar("d_nms_per_rad", d_nms_per_rad, |v| v >= 0.0, ">= 0")?;
    check_joint(inertia_kgm2, gravity_stiffness_nm_per_rad)?;
    check_scalar(
        "k_nm_per_rad + gravity_stiffness_nm_per_rad",
        k_nm_per_rad + gravity_stiffness_nm_per_rad,
        |v| v > 0.0,
        "> 0 (the total stiffness)",
    )?;
    let omega = ((k_nm_per_rad + gravity_stiffness_nm_per_rad) / inertia_kgm2).sqrt();
    Ok((
        omega / (2.0 * PI),
        d_nms_per_rad / (2.0 * omega * inertia_kgm2),
    ))
}

/// A joint's inertia (> 0) and gravity stiffness (finite), as both conversions take them.
fn check_joint(inertia_kgm2: f64, gravity_stiffness_nm_per_rad: f64) -> Result<(), ArmModelError> {
    check_scalar("inertia_kgm2", inertia_kgm2, |v| v > 0.0, "> 0")?;
    check_scalar(
        "gravity_stiffness_nm_per_rad",
        gravity_stiffness_nm_per_rad,
        |_| true,
        "a finite number",
    )
    .map(|_| ())
}

fn check_scalar(
    field: &str,
    value: f64,
    allowed: impl Fn(f64) -> bool,
    expected: &'static str,
) -> Result<f64, ArmModelError> {
    if !value.is_finite() {
        return Err(ArmModelError::NonFinite {
            field: field.into(),
            value,
        });
    }
    if !allowed(value) {
        return Err(ArmModelError::OutOfRange {
            field: field.into(),
            value,
            expected,
        });
    }
    Ok(value)
}

fn check_finite_rows<const N: usize>(field: &str, rows: &[[f64; N]]) -> Result<(), ArmModelError> {
    for (r, row) in rows.iter().enumerate() {
        for (c, &value) in row.iter().enumerate() {
            if !value.is_finite() {
                return Err(ArmModelError::NonFinite {
                    field: format!("{field}[{r}][{c}]"),
                    value,
                });
            }
        }
    }
    Ok(())
}

fn matrix3(rows: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| rows[r][c])
}

fn rms_about_mean(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let (count, sum) = values
        .clone()
        .fold((0usize, 0.0), |(n, s), v| (n + 1, s + v));
    if count == 0 {
        return 0.0;
    }
    let mean = sum / count as f64;
    (values.map(|v| (v - mean) * (v - mean)).sum::<f64>() / count as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_PI: f64 = 2.0 * PI;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs()).max(1e-300)
    }

    /// Joint 2 alone is excited (by the base's vertical acceleration); joints 1 and 3 are still.
    fn sdof_model() -> (ArmLinearModel, f64, f64, f64, f64) {
        let (m, k, d, b) = (0.35, 60.0, 0.9, -0.4);
        let mut arm = ArmMatrices::decoupled([0.02, m, 0.05], [3.0, k, 4.0], [0.1, d, 0.1]);
        arm.base_acc_gain[1][InputChannel::AccLinZ.index()] = b;
        (
            ArmLinearModel::new(arm, OutputMatrices::none()).unwrap(),
            m,
            k,
            d,
            b,
        )
    }

    /// The 2x2 block of joints 2-3 is coupled in mass and stiffness; joint 1 stands apart.
    fn coupled_arm() -> ArmMatrices {
        let mut arm = ArmMatrices::decoupled([0.1, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0; 3]);
        arm.mass_kgm2[1] = [0.0, 0.30, 0.08];
        arm.mass_kgm2[2] = [0.0, 0.08, 0.05];
        arm.stiffness_nm_per_rad[1] = [0.0, 40.0, 3.0];
        arm.stiffness_nm_per_rad[2] = [0.0, 3.0, 6.0];
        arm
    }

    /// Roots `lambda` of `det(K_b - lambda M_b) = 0` for 2x2 blocks, ascending (closed form).
    fn block_eigenvalues(m: [[f64; 2]; 2], k: [[f64; 2]; 2]) -> [f64; 2] {
        let qa = m[0][0] * m[1][1] - m[0][1] * m[1][0];
        let qb = -(k[0][0] * m[1][1] + k[1][1] * m[0][0] - k[0][1] * m[1][0] - k[1][0] * m[0][1]);
        let qc = k[0][0] * k[1][1] - k[0][1] * k[1][0];
        let root = (qb * qb - 4.0 * qa * qc).sqrt();
        [(-qb - root) / (2.0 * qa), (-qb + root) / (2.0 * qa)]
    }

    fn sine_inputs(
        n: usize,
        dt_s: f64,
        channel: InputChannel,
        amplitude: f64,
        f_hz: f64,
    ) -> Vec<[f64; INPUT_CHANNEL_COUNT]> {
        (0..n)
            .map(|i| {
                let mut u = [0.0; INPUT_CHANNEL_COUNT];
                u[channel.index()] = amplitude * (TWO_PI * f_hz * i as f64 * dt_s).sin();
                u
            })
            .collect()
    }

    #[test]
    fn sdof_response_equals_the_analytic_formula() {
        let (model, m, k, d, b) = sdof_model();
        let f_n = (k / m).sqrt() / TWO_PI;
        for f_hz in [0.0, 0.3, 0.8 * f_n, f_n, 1.3 * f_n, 3.0 * f_n, 10.0] {
            let w = TWO_PI * f_hz;
            let expected = b / Complex::new(k - w * w * m, w * d);
            let h = model.frequency_response(f_hz).unwrap();
            let got = h[(1, InputChannel::AccLinZ.index())];
            assert!(
                (got - expected).norm() <= 1e-12 * expected.norm(),
                "{f_hz} Hz"
            );
            let t = model.transmissibility(f_hz, InputChannel::AccLinZ).unwrap();
            assert!(close(t[1], expected.norm(), 1e-12));
            assert_eq!((t[0], t[2]), (0.0, 0.0));
            // Every other channel leaves the joints still.
            for c in InputChannel::ALL {
                if c != InputChannel::AccLinZ {
                    assert_eq!(model.transmissibility(f_hz, c).unwrap(), [0.0; 3]);
                }
            }
            // The negative frequency is the conjugate.
            let h_neg = model.frequency_response(-f_hz).unwrap();
            assert!((h_neg[(1, 2)] - got.conj()).norm() <= 1e-15 * got.norm());
        }
    }

    #[test]
    fn sdof_natural_frequency_and_damping_ratio() {
        let (model, m, k, d, _) = sdof_model();
        let f = model.natural_frequencies_hz().unwrap();
        let expected = [
            (k / m).sqrt() / TWO_PI,
            (3.0_f64 / 0.02).sqrt() / TWO_PI,
            (4.0_f64 / 0.05).sqrt() / TWO_PI,
        ];
        let mut sorted = expected;
        sorted.sort_by(f64::total_cmp);
        for (got, want) in f.iter().zip(sorted) {
            assert!(close(*got, want, 1e-12), "{got} vs {want}");
        }
        let zeta = model.modal_damping_ratios().unwrap();
        let mode = f
            .iter()
            .position(|&v| close(v, expected[0], 1e-12))
            .unwrap();
        assert!(close(
            zeta[mode].unwrap(),
            d / (2.0 * (k * m).sqrt()),
            1e-12
        ));
        assert!(close(
            single_joint_frequency_hz(m, k).unwrap(),
            expected[0],
            1e-15
        ));
    }

    #[test]
    fn output_response_includes_acceleration_and_feedthrough_terms() {
        let (m, k, d, b) = (0.35, 60.0, 0.9, -0.4);
        let mut arm = ArmMatrices::decoupled([0.02, m, 0.05], [3.0, k, 4.0], [0.1, d, 0.1]);
        arm.base_acc_gain[1][2] = b;
        arm.base_rot_gain_nm_per_rad[1][1] = 2.0;
        // Output 0: 2 kg times (0.5 m x''_2 + a_z) plus 19.62 N/rad of tilt; output 1: x_2.
        let mut outputs = OutputMatrices::zeros(2);
        outputs.c_xdd[0][1] = 2.0 * 0.5;
        outputs.c_a[0][2] = 2.0;
        outputs.c_t[0][1] = 19.62;
        outputs.c_x[1][1] = 1.0;
        let model = ArmLinearModel::new(arm, outputs).unwrap();
        assert_eq!(model.output_count(), 2);
        for f_hz in [0.5, 2.1, 7.0] {
            let w = TWO_PI * f_hz;
            let z = Complex::new(k - w * w * m, w * d);
            let g = model.output_response(f_hz).unwrap();
            assert_eq!(g.shape(), (2, INPUT_CHANNEL_COUNT));
            let want_az = (b / z) * (-w * w) + 2.0;
            let want_ry = (2.0 / z) * (-w * w) + 19.62;
            assert!((g[(0, 2)] - want_az).norm() <= 1e-12 * want_az.norm());
            assert!((g[(0, 7)] - want_ry).norm() <= 1e-12 * want_ry.norm());
            assert!((g[(1, 2)] - b / z).norm() <= 1e-12 * (b / z).norm());
            let t = model
                .output_transmissibility(f_hz, InputChannel::AccLinZ)
                .unwrap();
            assert!(close(t[0], want_az.norm(), 1e-12));
        }
    }

    #[test]
    fn predicted_sinusoid_has_the_analytic_rms_and_phase() {
        let (model, ..) = sdof_model();
        let dt_s = 0.002;
        let amplitude = 1.7;
        // Even and odd lengths, each an integer number of periods.
        for (n, periods) in [(1000_usize, 7_usize), (1001, 11)] {
            let f_hz = periods as f64 / (n as f64 * dt_s);
            let inputs = sine_inputs(n, dt_s, InputChannel::AccLinZ, amplitude, f_hz);
            let p = model.predict(&inputs, dt_s).unwrap();
            assert_eq!(p.len(), n);
            assert_eq!(p.output_count(), 0);
            assert_eq!(p.sample_period_s(), dt_s);
            let h = model.frequency_response(f_hz).unwrap()[(1, 2)];
            let rms = p.rms_x();
            let expected = amplitude * h.norm() / 2.0_f64.sqrt();
            assert!(close(rms[1], expected, 1e-3), "{} vs {expected}", rms[1]);
            assert!(close(rms[1], expected, 1e-10));
            assert!(rms[0].abs() < 1e-15 && rms[2].abs() < 1e-15);
            // Phase: project onto sin and cos; x = A |H| sin(w t + arg H).
            let (mut s, mut c) = (0.0, 0.0);
            for (i, x) in p.x_rad().iter().enumerate() {
                let wt = TWO_PI * f_hz * i as f64 * dt_s;
                s += x[1] * wt.sin();
                c += x[1] * wt.cos();
            }
            let phase = c.atan2(s);
            assert!((phase - h.arg()).abs() < 1e-9, "{phase} vs {}", h.arg());
            // Sample by sample.
            for (i, x) in p.x_rad().iter().enumerate() {
                let wt = TWO_PI * f_hz * i as f64 * dt_s;
                let want = amplitude * h.norm() * (wt + h.arg()).sin();
                assert!((x[1] - want).abs() < 1e-10 * amplitude * h.norm());
            }
        }
    }

    /// Gives `arm` base-acceleration and base-rotation gains on every joint.
    fn couple_to_the_base(arm: &mut ArmMatrices) {
        arm.base_acc_gain = [
            [0.0, 0.3, 0.0, 0.02, 0.0, 0.1],
            [0.5, 0.0, -0.4, 0.0, 0.2, 0.0],
            [0.1, 0.0, -0.1, 0.0, 0.05, 0.0],
        ];
        arm.base_rot_gain_nm_per_rad = [[0.0, 0.0, 0.3], [0.0, 4.0, 0.0], [1.0, 1.0, 0.0]];
    }

    #[test]
    fn prediction_is_linear_and_zero_for_zero_or_constant_input() {
        let mut arm = coupled_arm();
        arm.damping_nms_per_rad = [[0.2, 0.0, 0.0], [0.0, 0.5, 0.05], [0.0, 0.05, 0.1]];
        couple_to_the_base(&mut arm);
        let mut outputs = OutputMatrices::zeros(1);
        outputs.c_x[0] = [0.1, 0.2, 0.3];
        outputs.c_xdd[0] = [0.0, 1.0, 0.4];
        outputs.c_a[0][2] = 2.0;
        outputs.c_t[0][1] = 19.62;
        let model = ArmLinearModel::new(arm, outputs).unwrap();
        let dt_s = 0.005;
        // Two broadband, non-periodic records (leakage does not matter for linearity).
        let record = |seed: f64| -> Vec<[f64; INPUT_CHANNEL_COUNT]> {
            (0..777)
                .map(|i| {
                    let t = i as f64 * dt_s;
                    std::array::from_fn(|c| {
                        let c = c as f64;
                        (seed * 1.3 + c) * (TWO_PI * (0.7 + c * 0.9 + seed) * t).sin()
                            + 0.3 * (TWO_PI * (3.1 * seed + c) * t + c).cos()
                            + 0.1 * c
                    })
                })
                .collect()
        };
        let (u1, u2) = (record(0.37), record(1.91));
        let (alpha, beta) = (2.5, -0.75);
        let u: Vec<[f64; INPUT_CHANNEL_COUNT]> = u1
            .iter()
            .zip(&u2)
            .map(|(a, b)| std::array::from_fn(|c| alpha * a[c] + beta * b[c]))
            .collect();
        let (p1, p2, p) = (
            model.predict(&u1, dt_s).unwrap(),
            model.predict(&u2, dt_s).unwrap(),
            model.predict(&u, dt_s).unwrap(),
        );
        let scale = p.rms_x().iter().fold(0.0_f64, |s, v| s.max(*v));
        assert!(scale > 0.0);
        for i in 0..u.len() {
            for j in 0..3 {
                let want = alpha * p1.x_rad()[i][j] + beta * p2.x_rad()[i][j];
                assert!((p.x_rad()[i][j] - want).abs() < 1e-12 * scale);
            }
            let want = alpha * p1.y()[i][0] + beta * p2.y()[i][0];
            assert!((p.y()[i][0] - want).abs() < 1e-11 * p.rms_y()[0]);
        }

        let zero = model
            .predict(&vec![[0.0; INPUT_CHANNEL_COUNT]; 64], dt_s)
            .unwrap();
        assert!(zero.x_rad().iter().all(|x| *x == [0.0; 3]));
        assert!(zero.y().iter().all(|y| y[0] == 0.0));
        assert_eq!((zero.rms_x(), zero.rms_y()), ([0.0; 3], vec![0.0]));
        let constant = model
            .predict(&vec![[0.25; INPUT_CHANNEL_COUNT]; 64], dt_s)
            .unwrap();
        assert!(constant.rms_x().iter().all(|v| v.abs() < 1e-15));
    }

    #[test]
    fn coupled_block_frequencies_match_the_closed_form() {
        let arm = coupled_arm();
        let model = ArmLinearModel::new(arm.clone(), OutputMatrices::none()).unwrap();
        let block = |a: [[f64; 3]; 3]| [[a[1][1], a[1][2]], [a[2][1], a[2][2]]];
        let lb = block_eigenvalues(block(arm.mass_kgm2), block(arm.stiffness_nm_per_rad));
        let mut lambda = [5.0 / 0.1, lb[0], lb[1]];
        lambda.sort_by(f64::total_cmp);
        let f = model.natural_frequencies_hz().unwrap();
        for (got, l) in f.iter().zip(lambda) {
            assert!(close(*got, l.sqrt() / TWO_PI, 1e-12), "{got} vs {l}");
        }
        // Undamped: the response blows up at the coupled frequencies, not at the joints' own.
        assert_eq!(
            model.frequency_response(f[1]).unwrap_err(),
            ArmModelError::SingularAtFrequency { frequency_hz: f[1] }
        );
        assert!(model
            .frequency_response(40.0_f64.sqrt() / 0.30_f64.sqrt() / TWO_PI)
            .is_ok());

        // A slightly non-symmetric gravity gradient: real eigenvalues of M^-1 K still match.
        let mut skewed = arm.clone();
        skewed.stiffness_nm_per_rad[1][2] = 3.4;
        skewed.stiffness_nm_per_rad[2][1] = 2.7;
        let model = ArmLinearModel::new(skewed.clone(), OutputMatrices::none()).unwrap();
        let lb = block_eigenvalues(block(skewed.mass_kgm2), block(skewed.stiffness_nm_per_rad));
        let mut lambda = [50.0, lb[0], lb[1]];
        lambda.sort_by(f64::total_cmp);
        for (got, l) in model.natural_frequencies_hz().unwrap().iter().zip(lambda) {
            assert!(close(*got, l.sqrt() / TWO_PI, 1e-11), "{got} vs {l}");
        }
    }

    #[test]
    fn rayleigh_damping_gives_the_exact_modal_ratios() {
        let (alpha, beta) = (0.8, 0.004);
        let mut arm = coupled_arm();
        for r in 0..3 {
            for c in 0..3 {
                arm.damping_nms_per_rad[r][c] =
                    alpha * arm.mass_kgm2[r][c] + beta * arm.stiffness_nm_per_rad[r][c];
            }
        }
        let model = ArmLinearModel::new(arm, OutputMatrices::none()).unwrap();
        let f = model.natural_frequencies_hz().unwrap();
        let zeta = model.modal_damping_ratios().unwrap();
        for (f_hz, z) in f.iter().zip(zeta) {
            let w = TWO_PI * f_hz;
            assert!(close(z.unwrap(), alpha / (2.0 * w) + beta * w / 2.0, 1e-10));
        }
    }

    /// `x''` from `M x'' + D x' + K x = B u`, for the time-integration check.
    fn acceleration(
        arm: &ArmMatrices,
        m_inv: &Matrix3<f64>,
        x: &Vector3<f64>,
        v: &Vector3<f64>,
        u: &[f64; INPUT_CHANNEL_COUNT],
    ) -> Vector3<f64> {
        let k = matrix3(&arm.stiffness_nm_per_rad);
        let d = matrix3(&arm.damping_nms_per_rad);
        let mut f = -(k * x) - d * v;
        for r in 0..3 {
            let gains = arm.base_acc_gain[r]
                .iter()
                .chain(&arm.base_rot_gain_nm_per_rad[r]);
            f[r] += gains.zip(u).map(|(g, u)| g * u).sum::<f64>();
        }
        m_inv * f
    }

    #[test]
    fn prediction_matches_time_integration_of_a_coupled_arm() {
        let mut arm = coupled_arm();
        // Rayleigh damping (decay rate >= alpha / 2 on every mode) plus a non-proportional part.
        let (alpha, beta) = (2.0, 0.01);
        for r in 0..3 {
            for c in 0..3 {
                arm.damping_nms_per_rad[r][c] =
                    alpha * arm.mass_kgm2[r][c] + beta * arm.stiffness_nm_per_rad[r][c];
            }
        }
        arm.damping_nms_per_rad[1][2] += 0.03;
        arm.damping_nms_per_rad[0][0] += 0.05;
        arm.stiffness_nm_per_rad[0][1] = 0.5; // yaw couples weakly to joint 2
        couple_to_the_base(&mut arm);
        let mut outputs = OutputMatrices::zeros(2);
        outputs.c_x[0] = [0.0, 0.6, 0.3];
        outputs.c_xdd[0] = [0.0, 1.0, 0.4];
        outputs.c_a[0] = [0.0, 0.0, 2.0, 0.0, 0.1, 0.0];
        outputs.c_t[0] = [0.0, 19.62, 0.0];
        outputs.c_xdd[1] = [0.5, 0.0, 0.0];
        outputs.c_a[1][1] = 2.0;
        let model = ArmLinearModel::new(arm.clone(), outputs.clone()).unwrap();

        // Each channel: two sinusoids at multiples of 1 / (4 s), below the 50 Hz Nyquist rate.
        let input = |t: f64| -> [f64; INPUT_CHANNEL_COUNT] {
            std::array::from_fn(|c| {
                let c_f = c as f64;
                let f1 = 0.25 * (3 + c) as f64;
                let f2 = 0.25 * (11 + 2 * c) as f64;
                (1.0 + 0.1 * c_f) * (TWO_PI * f1 * t + 0.3 * c_f).sin()
                    + 0.4 * (TWO_PI * f2 * t - c_f).cos()
            })
        };
        let m_inv = matrix3(&arm.mass_kgm2).try_inverse().unwrap();
        let (dt_s, substeps, settle, n) = (0.01, 10, 3600, 400);
        let h = dt_s / substeps as f64;
        let (mut x, mut v) = (Vector3::zeros(), Vector3::zeros());
        let mut inputs = Vec::with_capacity(n);
        let mut sim_x = Vec::with_capacity(n);
        let mut sim_y = Vec::with_capacity(n);
        for step in 0..settle + n {
            let t0 = step as f64 * dt_s;
            if step >= settle {
                let u = input(t0);
                let xdd = acceleration(&arm, &m_inv, &x, &v, &u);
                let y: Vec<f64> = (0..2)
                    .map(|i| {
                        (0..3)
                            .map(|j| outputs.c_x[i][j] * x[j] + outputs.c_xdd[i][j] * xdd[j])
                            .sum::<f64>()
                            + (0..6).map(|c| outputs.c_a[i][c] * u[c]).sum::<f64>()
                            + (0..3).map(|c| outputs.c_t[i][c] * u[6 + c]).sum::<f64>()
                    })
                    .collect();
                inputs.push(u);
                sim_x.push(x);
                sim_y.push(y);
            }
            for sub in 0..substeps {
                let t = t0 + sub as f64 * h;
                let (u0, um, u1) = (input(t), input(t + 0.5 * h), input(t + h));
                let a1 = acceleration(&arm, &m_inv, &x, &v, &u0);
                let (x2, v2) = (x + v * (0.5 * h), v + a1 * (0.5 * h));
                let a2 = acceleration(&arm, &m_inv, &x2, &v2, &um);
                let (x3, v3) = (x + v2 * (0.5 * h), v + a2 * (0.5 * h));
                let a3 = acceleration(&arm, &m_inv, &x3, &v3, &um);
                let (x4, v4) = (x + v3 * h, v + a3 * h);
                let a4 = acceleration(&arm, &m_inv, &x4, &v4, &u1);
                x += (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
                v += (a1 + a2 * 2.0 + a3 * 2.0 + a4) * (h / 6.0);
            }
        }

        let p = model.predict(&inputs, dt_s).unwrap();
        let rms_x = p.rms_x();
        let rms_y = p.rms_y();
        for j in 0..3 {
            assert!(rms_x[j] > 1e-4, "joint {j} is excited");
            for (pred, sim) in p.x_rad().iter().zip(&sim_x) {
                assert!((pred[j] - sim[j]).abs() < 1e-6 * rms_x[j], "joint {j}");
            }
        }
        for i in 0..2 {
            for (pred, sim) in p.y().iter().zip(&sim_y) {
                assert!((pred[i] - sim[i]).abs() < 1e-6 * rms_y[i], "output {i}");
            }
        }
    }

    #[test]
    fn nyquist_bin_takes_the_real_part_of_the_response() {
        let (model, ..) = sdof_model();
        let dt_s = 0.01;
        let inputs: Vec<[f64; INPUT_CHANNEL_COUNT]> = (0..8)
            .map(|i| {
                let mut u = [0.0; INPUT_CHANNEL_COUNT];
                u[2] = if i % 2 == 0 { 0.9 } else { -0.9 };
                u
            })
            .collect();
        let p = model.predict(&inputs, dt_s).unwrap();
        let h = model.frequency_response(0.5 / dt_s).unwrap()[(1, 2)];
        for (x, u) in p.x_rad().iter().zip(&inputs) {
            assert!((x[1] - h.re * u[2]).abs() < 1e-15);
        }
    }

    #[test]
    fn free_mode_has_zero_frequency_and_no_damping_ratio() {
        let mut arm = ArmMatrices::decoupled([0.02, 0.35, 0.05], [0.0, 60.0, 4.0], [0.1; 3]);
        arm.base_acc_gain[0][1] = 0.3;
        let model = ArmLinearModel::new(arm, OutputMatrices::none()).unwrap();
        assert_eq!(model.natural_frequencies_hz().unwrap()[0], 0.0);
        assert_eq!(model.modal_damping_ratios().unwrap()[0], None);
        assert!(matches!(
            model.frequency_response(0.0),
            Err(ArmModelError::SingularAtFrequency { .. })
        ));
        // The mean is removed, so the 0 Hz bin is never needed.
        let inputs = sine_inputs(100, 0.01, InputChannel::AccLinY, 1.0, 2.0);
        let p = model.predict(&inputs, 0.01).unwrap();
        let w = TWO_PI * 2.0;
        let expected = 0.3 / Complex::new(-w * w * 0.02, w * 0.1).norm() / 2.0_f64.sqrt();
        assert!(close(p.rms_x()[0], expected, 1e-10));
    }

    #[test]
    fn statically_unstable_equilibrium_is_an_error() {
        let arm = ArmMatrices::decoupled([0.02, 0.5, 0.05], [3.0, -2.0, 4.0], [0.1; 3]);
        let model = ArmLinearModel::new(arm, OutputMatrices::none()).unwrap();
        let err = model.natural_frequencies_hz().unwrap_err();
        match err {
            ArmModelError::StaticallyUnstable {
                mode,
                eigenvalue_rad2_per_s2,
            } => {
                assert_eq!(mode, 0);
                assert!(close(eigenvalue_rad2_per_s2, -2.0 / 0.5, 1e-12));
            }
            ref other => panic!("{other}"),
        }
        assert!(model.modal_damping_ratios().is_err());
        assert!(err.to_string().contains("rad^2/s^2 is negative"), "{err}");
    }

    #[test]
    fn impedance_and_target_round_trip() {
        for (f_hz, zeta, inertia, k_grav) in [
            (2.0, 0.15, 0.35, 1.2),
            (0.8, 0.0, 0.05, -0.3),
            (5.0, 1.0, 0.02, 0.0),
            (1.1, 0.05, 0.6, 28.0),
        ] {
            let (k, d) = impedance_for_target(f_hz, zeta, inertia, k_grav).unwrap();
            let w = TWO_PI * f_hz;
            assert!(close(k, w * w * inertia - k_grav, 1e-15));
            assert!(close(d, 2.0 * zeta * w * inertia, 1e-15));
            let (f_back, zeta_back) = target_for_impedance(k, d, inertia, k_grav).unwrap();
            assert!(close(f_back, f_hz, 1e-12) && (zeta_back - zeta).abs() < 1e-12);
            assert!(close(
                single_joint_frequency_hz(inertia, k + k_grav).unwrap(),
                f_hz,
                1e-12
            ));
            // The designed joint, held alone in a model, has the target frequency and ratio.
            let arm = ArmMatrices::decoupled([inertia, 1.0, 1.0], [k + k_grav, 1e4, 2e4], [d; 3]);
            let model = ArmLinearModel::new(arm, OutputMatrices::none()).unwrap();
            assert!(close(
                model.natural_frequencies_hz().unwrap()[0],
                f_hz,
                1e-12
            ));
            let z = model.modal_damping_ratios().unwrap()[0].unwrap();
            assert!((z - zeta).abs() < 1e-12);
        }
    }

    #[test]
    fn target_below_the_gravity_frequency_needs_a_negative_spring() {
        let err = impedance_for_target(0.5, 0.1, 0.1, 4.0).unwrap_err();
        let w = TWO_PI * 0.5;
        assert_eq!(
            err,
            ArmModelError::TargetNeedsNegativeStiffness {
                frequency_hz: 0.5,
                inertia_kgm2: 0.1,
                gravity_stiffness_nm_per_rad: 4.0,
                stiffness_nm_per_rad: w * w * 0.1 - 4.0,
            }
        );
        let message = err.to_string();
        assert!(message.contains("target frequency_hz = 0.5"), "{message}");
        assert!(message.contains("frequency_hz >= 1.0065"), "{message}");
        // Exactly at the gravity frequency the spring is zero, which is allowed.
        let f0 = (4.0_f64 / 0.1).sqrt() / TWO_PI;
        let (k, _) = impedance_for_target(f0, 0.1, 0.1, 4.0).unwrap();
        assert!(k.abs() < 1e-12);
        // Invalid design inputs.
        assert!(matches!(
            impedance_for_target(0.0, 0.1, 0.1, 0.0),
            Err(ArmModelError::OutOfRange { ref field, .. }) if field == "frequency_hz"
        ));
        assert!(matches!(
            impedance_for_target(1.0, -0.1, 0.1, 0.0),
            Err(ArmModelError::OutOfRange { ref field, .. }) if field == "damping_ratio"
        ));
        assert!(matches!(
            impedance_for_target(1.0, 0.1, 0.1, f64::NAN),
            Err(ArmModelError::NonFinite { ref field, .. })
                if field == "gravity_stiffness_nm_per_rad"
        ));
        assert!(matches!(
            target_for_impedance(1.0, 0.1, 0.1, -1.0),
            Err(ArmModelError::OutOfRange { ref field, .. })
                if field == "k_nm_per_rad + gravity_stiffness_nm_per_rad"
        ));
        assert!(matches!(
            single_joint_frequency_hz(0.1, -1.0),
            Err(ArmModelError::OutOfRange { .. })
        ));
        assert!(matches!(
            single_joint_frequency_hz(0.0, 1.0),
            Err(ArmModelError::OutOfRange { .. })
        ));
    }

    #[test]
    fn construction_rejects_bad_matrices() {
        let good = ArmMatrices::decoupled([0.1; 3], [1.0; 3], [0.1; 3]);

        let mut arm = good.clone();
        arm.mass_kgm2 = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        match ArmLinearModel::new(arm, OutputMatrices::none()).unwrap_err() {
            ArmModelError::NotPositiveDefinite {
                field,
                min_eigenvalue,
            } => {
                assert_eq!(field, "mass_kgm2");
                assert!((min_eigenvalue + 1.0).abs() < 1e-12);
            }
            other => panic!("{other}"),
        }

        let mut arm = good.clone();
        arm.mass_kgm2[2][2] = 0.0;
        assert!(matches!(
            ArmLinearModel::new(arm, OutputMatrices::none()),
            Err(ArmModelError::NotPositiveDefinite { .. })
        ));

        let mut arm = good.clone();
        arm.mass_kgm2[0][2] = 0.01;
        assert_eq!(
            ArmLinearModel::new(arm, OutputMatrices::none()).unwrap_err(),
            ArmModelError::NotSymmetric {
                field: "mass_kgm2",
                row: 0,
                col: 2,
                value: 0.01,
                transposed: 0.0
            }
        );

        let mut arm = good.clone();
        arm.stiffness_nm_per_rad[2][1] = f64::NAN;
        let err = ArmLinearModel::new(arm, OutputMatrices::none()).unwrap_err();
        assert!(matches!(err, ArmModelError::NonFinite { ref field, value }
                if field == "stiffness_nm_per_rad[2][1]" && value.is_nan()));
        assert_eq!(
            err.to_string(),
            "stiffness_nm_per_rad[2][1] = NaN is not finite (expected: a finite number)"
        );

        let mut arm = good.clone();
        arm.base_acc_gain[1][5] = f64::INFINITY;
        assert!(matches!(
            ArmLinearModel::new(arm, OutputMatrices::none()),
            Err(ArmModelError::NonFinite { ref field, .. }) if field == "base_acc_gain[1][5]"
        ));

        let mut outputs = OutputMatrices::zeros(2);
        outputs.c_t[1][0] = f64::NAN;
        assert!(matches!(
            ArmLinearModel::new(good.clone(), outputs),
            Err(ArmModelError::NonFinite { ref field, .. }) if field == "c_t[1][0]"
        ));

        let mut outputs = OutputMatrices::zeros(2);
        outputs.c_a.pop();
        let err = ArmLinearModel::new(good.clone(), outputs).unwrap_err();
        assert_eq!(
            err,
            ArmModelError::DimensionMismatch {
                field: "c_a",
                rows: 1,
                expected_rows: 2
            }
        );
        assert_eq!(
            err.to_string(),
            "c_a has 1 rows (expected: 2, the rows of c_x)"
        );

        // A symmetric M within the tolerance is accepted and symmetrised.
        let mut arm = good;
        arm.mass_kgm2[0][1] = 1e-12;
        assert!(ArmLinearModel::new(arm, OutputMatrices::none()).is_ok());
    }

    #[test]
    fn predict_rejects_bad_series() {
        let (model, ..) = sdof_model();
        let one = vec![[0.0; INPUT_CHANNEL_COUNT]; 1];
        assert_eq!(
            model.predict(&one, 0.01).unwrap_err(),
            ArmModelError::TooFewSamples {
                field: "inputs",
                count: 1,
                minimum: 2
            }
        );
        let mut inputs = vec![[0.0; INPUT_CHANNEL_COUNT]; 16];
        assert!(matches!(
            model.predict(&inputs, 0.0),
            Err(ArmModelError::OutOfRange { ref field, .. }) if field == "sample_period_s"
        ));
        assert!(matches!(
            model.predict(&inputs, f64::NAN),
            Err(ArmModelError::NonFinite { ref field, .. }) if field == "sample_period_s"
        ));
        inputs[3][4] = f64::NEG_INFINITY;
        assert!(matches!(
            model.predict(&inputs, 0.01),
            Err(ArmModelError::NonFinite { ref field, .. }) if field == "inputs[3][4]"
        ));
        assert!(matches!(
            model.frequency_response(f64::INFINITY),
            Err(ArmModelError::NonFinite { .. })
        ));
    }

    #[test]
    fn messages_name_field_value_and_expectation() {
        let cases = [
            (
                ArmModelError::OutOfRange {
                    field: "sample_period_s".into(),
                    value: -1.0,
                    expected: "> 0",
                },
                "sample_period_s = -1 is out of range (expected: > 0)",
            ),
            (
                ArmModelError::NotPositiveDefinite {
                    field: "mass_kgm2",
                    min_eigenvalue: -0.5,
                },
                "mass_kgm2 has smallest eigenvalue -0.5 (expected: positive definite, all \
                 eigenvalues > 0)",
            ),
            (
                ArmModelError::TooFewSamples {
                    field: "inputs",
                    count: 1,
                    minimum: 2,
                },
                "inputs has 1 samples (expected: at least 2)",
            ),
        ];
        for (err, message) in cases {
            assert_eq!(err.to_string(), message);
        }
        let err = ArmModelError::NotSymmetric {
            field: "mass_kgm2",
            row: 0,
            col: 1,
            value: 0.1,
            transposed: 0.2,
        };
        assert!(err
            .to_string()
            .starts_with("mass_kgm2[0][1] = 0.1 differs from mass_kgm2[1][0] = 0.2"));
        let err = ArmModelError::SingularAtFrequency { frequency_hz: 2.5 };
        assert!(err.to_string().contains("frequency_hz = 2.5"));
        let boxed: Box<dyn std::error::Error> = Box::new(err);
        assert!(!boxed.to_string().is_empty());
    }

    #[test]
    fn input_channels_are_in_the_documented_order() {
        for (i, c) in InputChannel::ALL.iter().enumerate() {
            assert_eq!(c.index(), i);
            assert_eq!(InputChannel::from_index(i), Some(*c));
        }
        assert_eq!(InputChannel::from_index(INPUT_CHANNEL_COUNT), None);
        assert_eq!(InputChannel::AccLinZ.index(), 2);
        assert_eq!(InputChannel::AccAngX.name(), "acc_ang_x_radps2");
        assert_eq!(InputChannel::RotY.index(), 7);
    }
}
