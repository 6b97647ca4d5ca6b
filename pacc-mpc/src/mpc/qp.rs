//! Sparse QP of the MPC: variable/row layout and the fill routines for P, q, A and b.
//!
//! Clarabel form: minimise `1/2 z' P z + q' z` subject to `A z + s = b`, `s` in
//! `{0}^(n_x N) x R+^m` (`n_x` = 12, or 18 with the arm-aware prediction's arm states).
//! Variables `z = (x_1..x_N, u_0..u_{N-1}, slack_1..slack_N)`; rows:
//! the dynamics equalities, five force rows per leg and step (four pyramid faces and the upper
//! bound; a sixth for the lower bound when `f_min > 0`, otherwise the pyramid implies
//! `f_z >= 0`), and (with the support constraint) four edge rows sharing one slack and the
//! slack's sign row per step. Support group k (k = 1..=N) constrains x_k with the static ZMP,
//! or x_{k-1} and the horizontal forces of u_{k-1} with the dynamic ZMP (x_0 is data).
//!
//! The sparsity pattern never changes: [`fill_constraint_matrix`] emits every entry that can
//! ever be non-zero, in a fixed order, whatever the values (zeros included). It is run once
//! with a [`PatternRecorder`] to build the CSC pattern and then with a [`ValueWriter`] each
//! solve. Swing legs keep their force variables: their dynamics columns and force rows are
//! written as zeros (a force row becomes `0 <= 1`), so their forces only see the cost and
//! are decoupled from the rest of the problem.

use super::arm_prediction::{ArmStep, ARM_Q, NXA};
use super::model::{StepModel, ANGVEL, NU, NX, POS, RPY, VEL};
use super::support::{SupportPolygon, MAX_EDGES};
use super::ForceLimits;
use clarabel::algebra::CscMatrix;
use nalgebra::{SMatrix, Vector2};

/// Force rows per leg: four pyramid faces and the upper normal-force bound, plus the lower
/// bound when it is positive.
const FORCE_ROWS_MAX: usize = 6;
/// Structurally non-zero entries of a rotation about z (the Euler-rate map `Rz(psi)^T`).
const YAW_ROTATION_PATTERN: [(usize, usize); 5] = [(0, 0), (0, 1), (1, 0), (1, 1), (2, 2)];
/// Right-hand side of a disabled inequality row (`0 <= 1`).
const INACTIVE_ROW_RHS: f64 = 1.0;

/// Index arithmetic of the QP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Layout {
    /// Horizon N.
    pub n: usize,
    /// Whether slack variables and support rows exist.
    pub support: bool,
    /// Whether each leg has a lower normal-force bound row (`f_min > 0`).
    pub f_min_row: bool,
    /// Whether the support rows hold the dynamic ZMP (entries on the horizontal forces).
    pub dynamic_support: bool,
    /// Whether the states include the arm's (the arm-aware prediction: `NXA` states, dense
    /// explicit dynamics rows).
    pub arm: bool,
}

impl Layout {
    /// States per stage.
    pub fn nx(&self) -> usize {
        if self.arm {
            NXA
        } else {
            NX
        }
    }
    /// Column of state component `j` of x_k, k in 1..=N.
    pub fn x(&self, k: usize, j: usize) -> usize {
        debug_assert!(k >= 1 && k <= self.n && j < self.nx());
        (k - 1) * self.nx() + j
    }
    /// Column of force component `c` of leg `leg` in step k, k in 0..N.
    pub fn u(&self, k: usize, leg: usize, c: usize) -> usize {
        debug_assert!(k < self.n && leg < 4 && c < 3);
        self.n * self.nx() + k * NU + leg * 3 + c
    }
    /// Column of the support slack of x_k, k in 1..=N.
    pub fn slack(&self, k: usize) -> usize {
        debug_assert!(self.support && k >= 1 && k <= self.n);
        self.n * (self.nx() + NU) + (k - 1)
    }
    /// State whose CoM the support group k (1..=N) constrains: x_k (static ZMP) or x_{k-1}
    /// (dynamic ZMP); `None` for the measured x_0.
    pub fn support_state(&self, k: usize) -> Option<usize> {
        if self.dynamic_support {
            (k >= 2).then(|| k - 1)
        } else {
            Some(k)
        }
    }
    /// Step whose forces enter support group k (dynamic ZMP only): k - 1.
    pub fn support_force_step(&self, k: usize) -> Option<usize> {
        self.dynamic_support.then(|| k - 1)
    }
    /// Force rows per leg.
    pub fn force_rows_per_leg(&self) -> usize {
        if self.f_min_row {
            FORCE_ROWS_MAX
        } else {
            FORCE_ROWS_MAX - 1
        }
    }
    /// Number of variables.
    pub fn n_var(&self) -> usize {
        self.n * (self.nx() + NU) + if self.support { self.n } else { 0 }
    }
    /// Number of equality rows (dynamics).
    pub fn n_eq(&self) -> usize {
        self.n * self.nx()
    }
    /// Number of inequality rows.
    pub fn n_ineq(&self) -> usize {
        self.n * 4 * self.force_rows_per_leg()
            + if self.support {
                self.n * (MAX_EDGES + 1)
            } else {
                0
            }
    }
    /// Row of the dynamics equality for state component `j` of x_{k+1}, k in 0..N.
    pub fn dyn_row(&self, k: usize, j: usize) -> usize {
        k * self.nx() + j
    }
    /// Row `r` of the force constraints of leg `leg` in step k.
    pub fn force_row(&self, k: usize, leg: usize, r: usize) -> usize {
        debug_assert!(r < self.force_rows_per_leg());
        self.n_eq() + (k * 4 + leg) * self.force_rows_per_leg() + r
    }
    /// Row of the soft support constraint of edge `e` at x_k, k in 1..=N.
    pub fn support_row(&self, k: usize, e: usize) -> usize {
        self.n_eq() + self.n * 4 * self.force_rows_per_leg() + (k - 1) * MAX_EDGES + e
    }
    /// Row of `slack >= 0` of x_k, k in 1..=N.
    pub fn slack_row(&self, k: usize) -> usize {
        self.n_eq() + self.n * 4 * self.force_rows_per_leg() + self.n * MAX_EDGES + (k - 1)
    }
}

/// Receives the entries of a sparse matrix in emission order.
pub(crate) trait EntrySink {
    fn put(&mut self, row: usize, col: usize, value: f64);
}

/// Records the pattern (and the first values) of a matrix.
#[derive(Debug, Default)]
pub(crate) struct PatternRecorder {
    entries: Vec<(usize, usize, f64)>,
}

impl EntrySink for PatternRecorder {
    fn put(&mut self, row: usize, col: usize, value: f64) {
        self.entries.push((row, col, value));
    }
}

/// A recorded pattern in CSC form with the map from emission order to CSC slot.
#[derive(Debug)]
pub(crate) struct CscPattern {
    /// The matrix with the recorded values.
    pub matrix: CscMatrix<f64>,
    /// `slot\[e\]` = index in `matrix.nzval` of the e-th emitted entry.
    pub slot: Vec<usize>,
    /// `(row, col)` of each emitted entry, to check later emissions against (debug builds).
    pub coords: Vec<(usize, usize)>,
}

impl PatternRecorder {
    /// Builds the CSC matrix of size `m x n`. Panics on duplicate entries (a defect of the
    /// fill routine, caught by the tests).
    pub fn into_csc(self, m: usize, n: usize) -> CscPattern {
        let entries = self.entries;
        let mut order: Vec<usize> = (0..entries.len()).collect();
        order.sort_by_key(|&e| (entries[e].1, entries[e].0));
        let mut colptr = vec![0usize; n + 1];
        let mut rowval = Vec::with_capacity(entries.len());
        let mut nzval = Vec::with_capacity(entries.len());
        let mut slot = vec![0usize; entries.len()];
        for (pos, &e) in order.iter().enumerate() {
            let (row, col, value) = entries[e];
            assert!(row < m && col < n, "entry ({row}, {col}) outside {m} x {n}");
            if pos > 0 {
                let (prow, pcol, _) = entries[order[pos - 1]];
                assert!((prow, pcol) != (row, col), "duplicate entry ({row}, {col})");
            }
            colptr[col + 1] += 1;
            rowval.push(row);
            nzval.push(value);
            slot[e] = pos;
        }
        for c in 0..n {
            colptr[c + 1] += colptr[c];
        }
        CscPattern {
            matrix: CscMatrix::new(m, n, colptr, rowval, nzval),
            slot,
            coords: entries.iter().map(|&(r, c, _)| (r, c)).collect(),
        }
    }
}

/// Writes values into the CSC slots of a recorded pattern, in emission order.
pub(crate) struct ValueWriter<'a> {
    pub nzval: &'a mut [f64],
    pub slot: &'a [usize],
    pub coords: &'a [(usize, usize)],
    pub next: usize,
}

impl EntrySink for ValueWriter<'_> {
    fn put(&mut self, row: usize, col: usize, value: f64) {
        debug_assert_eq!(self.coords[self.next], (row, col), "pattern changed");
        let _ = (row, col);
        self.nzval[self.slot[self.next]] = value;
        self.next += 1;
    }
}

/// The data the constraint rows and their right-hand sides are written from.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowData<'a> {
    pub limits: &'a ForceLimits,
    /// The model of step k, k in 0..N.
    pub steps: &'a [StepModel],
    /// The polygon of support group k (k in 1..=N, at index k - 1; empty without support
    /// rows).
    pub support: &'a [SupportPolygon],
    /// The dynamic ZMP's sensitivity to the summed horizontal ground force,
    /// `h / (m g - F_z)` (unused with the static ZMP and with the arm, whose `arm_zmp` holds
    /// it).
    pub zmp_force_gain_m_per_n: f64,
    /// With the arm: the explicit dynamics of step k, k in 0..N (empty without).
    pub arm_steps: &'a [ArmStep],
    /// With the arm: the ZMP of support group k (k in 1..=N, at index k - 1; empty without).
    pub arm_zmp: &'a [ArmZmp],
}

/// The ZMP a support group constrains, as an affine map of the group's state and forces (see
/// [`Layout::support_state`], [`Layout::support_force_step`]): `zmp_xy = zx X + zu u + z0`,
/// in the frame of the group's polygon (the static ZMP shift is in the polygon).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ArmZmp {
    pub zx: SMatrix<f64, 2, NXA>,
    pub zu: SMatrix<f64, 2, NU>,
    pub z0: Vector2<f64>,
}

impl ArmZmp {
    /// The bare CoM.
    pub fn com() -> Self {
        let mut zx = SMatrix::zeros();
        zx[(0, POS)] = 1.0;
        zx[(1, POS + 1)] = 1.0;
        Self {
            zx,
            zu: SMatrix::zeros(),
            z0: Vector2::zeros(),
        }
    }
}

/// Emits every entry of A from `rows`; with the arm, the dynamics and support rows come from
/// its explicit steps and ZMP maps.
pub(crate) fn fill_constraint_matrix(layout: &Layout, rows: &RowData, sink: &mut impl EntrySink) {
    let RowData {
        limits,
        steps,
        support,
        zmp_force_gain_m_per_n,
        arm_steps,
        arm_zmp,
    } = *rows;
    let n = layout.n;
    if layout.arm {
        fill_arm_dynamics(layout, arm_steps, sink);
    } else {
        fill_srbd_dynamics(layout, steps, sink);
    }
    for (k, step) in steps.iter().enumerate().take(n) {
        for leg in 0..4 {
            let on = if step.contact[leg] { 1.0 } else { 0.0 };
            let mu = limits.friction_coefficient * on;
            let (fx, fy, fz) = (
                layout.u(k, leg, 0),
                layout.u(k, leg, 1),
                layout.u(k, leg, 2),
            );
            let row = |r| layout.force_row(k, leg, r);
            // +-f_x - mu f_z <= 0, +-f_y - mu f_z <= 0
            sink.put(row(0), fx, on);
            sink.put(row(0), fz, -mu);
            sink.put(row(1), fx, -on);
            sink.put(row(1), fz, -mu);
            sink.put(row(2), fy, on);
            sink.put(row(2), fz, -mu);
            sink.put(row(3), fy, -on);
            sink.put(row(3), fz, -mu);
            // f_z <= f_max (and -f_z <= -f_min)
            sink.put(row(4), fz, on);
            if layout.f_min_row {
                sink.put(row(5), fz, -on);
            }
        }
    }
    if layout.support && layout.arm {
        fill_arm_support(layout, support, arm_zmp, sink);
    } else if layout.support {
        for k in 1..=n {
            let poly = &support[k - 1];
            for e in 0..MAX_EDGES {
                // n . p_xy - slack <= offset - margin
                let normal = if poly.active[e] {
                    poly.normal[e]
                } else {
                    nalgebra::Vector2::zeros()
                };
                let row = layout.support_row(k, e);
                if let Some(ks) = layout.support_state(k) {
                    sink.put(row, layout.x(ks, POS), normal.x);
                    sink.put(row, layout.x(ks, POS + 1), normal.y);
                }
                if let Some(kf) = layout.support_force_step(k) {
                    // The ZMP moves against the summed horizontal ground force.
                    for leg in 0..4 {
                        let on = if steps[kf].contact[leg] { 1.0 } else { 0.0 };
                        let g = -zmp_force_gain_m_per_n * on;
                        sink.put(row, layout.u(kf, leg, 0), g * normal.x);
                        sink.put(row, layout.u(kf, leg, 1), g * normal.y);
                    }
                }
                sink.put(row, layout.slack(k), -1.0);
            }
            sink.put(layout.slack_row(k), layout.slack(k), -1.0);
        }
    }
}

/// The rigid body's dynamics rows in their sparse trapezoidal form (see [`StepModel`]).
fn fill_srbd_dynamics(layout: &Layout, steps: &[StepModel], sink: &mut impl EntrySink) {
    for (k, step) in steps.iter().enumerate().take(layout.n) {
        // rpy+ - rpy - dt/2 T (w + w+) = 0,  p+ - p - dt/2 (v + v+) = 0,
        // w+ - w - B_w u = e_w,               v+ - v - B_v u = e_v   (x_0 terms in b).
        let half_dt = 0.5 * step.dt_s;
        for j in 0..NX {
            sink.put(layout.dyn_row(k, j), layout.x(k + 1, j), 1.0);
        }
        for (r, c) in YAW_ROTATION_PATTERN {
            sink.put(
                layout.dyn_row(k, RPY + r),
                layout.x(k + 1, ANGVEL + c),
                -half_dt * step.rpy_rate_from_angvel[(r, c)],
            );
        }
        for r in 0..3 {
            sink.put(
                layout.dyn_row(k, POS + r),
                layout.x(k + 1, VEL + r),
                -half_dt,
            );
        }
        if k >= 1 {
            for j in 0..NX {
                sink.put(layout.dyn_row(k, j), layout.x(k, j), -1.0);
            }
            for (r, c) in YAW_ROTATION_PATTERN {
                sink.put(
                    layout.dyn_row(k, RPY + r),
                    layout.x(k, ANGVEL + c),
                    -half_dt * step.rpy_rate_from_angvel[(r, c)],
                );
            }
            for r in 0..3 {
                sink.put(layout.dyn_row(k, POS + r), layout.x(k, VEL + r), -half_dt);
            }
        }
        for leg in 0..4 {
            let b = step.leg_blocks(leg);
            for c in 0..3 {
                let col = layout.u(k, leg, c);
                for r in 0..3 {
                    sink.put(layout.dyn_row(k, ANGVEL + r), col, -b.angvel[(r, c)]);
                }
                sink.put(layout.dyn_row(k, VEL + c), col, -b.vel);
            }
        }
    }
}

/// The arm-aware dynamics rows `x_{k+1} - Phi x_k - Gamma u_k = c` (x_0 terms in b), dense.
fn fill_arm_dynamics(layout: &Layout, steps: &[ArmStep], sink: &mut impl EntrySink) {
    for (k, st) in steps.iter().enumerate().take(layout.n) {
        for j in 0..NXA {
            let row = layout.dyn_row(k, j);
            sink.put(row, layout.x(k + 1, j), 1.0);
            if k >= 1 {
                for l in 0..NXA {
                    sink.put(row, layout.x(k, l), -st.phi[(j, l)]);
                }
            }
            for leg in 0..4 {
                for c in 0..3 {
                    sink.put(row, layout.u(k, leg, c), -st.gamma[(j, 3 * leg + c)]);
                }
            }
        }
    }
}

/// The arm-aware support rows `n . (zx X + zu u) - slack <= ...`, dense in the group's state
/// and forces.
fn fill_arm_support(
    layout: &Layout,
    support: &[SupportPolygon],
    zmp: &[ArmZmp],
    sink: &mut impl EntrySink,
) {
    for k in 1..=layout.n {
        let (poly, z) = (&support[k - 1], &zmp[k - 1]);
        for e in 0..MAX_EDGES {
            let normal = if poly.active[e] {
                poly.normal[e]
            } else {
                Vector2::zeros()
            };
            let row = layout.support_row(k, e);
            if let Some(ks) = layout.support_state(k) {
                for l in 0..NXA {
                    let v = normal.x * z.zx[(0, l)] + normal.y * z.zx[(1, l)];
                    sink.put(row, layout.x(ks, l), v);
                }
            }
            if let Some(kf) = layout.support_force_step(k) {
                for leg in 0..4 {
                    for c in 0..3 {
                        let col = 3 * leg + c;
                        let v = normal.x * z.zu[(0, col)] + normal.y * z.zu[(1, col)];
                        sink.put(row, layout.u(kf, leg, c), v);
                    }
                }
            }
            sink.put(row, layout.slack(k), -1.0);
        }
        sink.put(layout.slack_row(k), layout.slack(k), -1.0);
    }
}

/// Writes b from `rows`. `x0` is the measured state.
pub(crate) fn fill_rhs(
    layout: &Layout,
    rows: &RowData,
    support_margin_m: f64,
    x0: &[f64],
    b: &mut [f64],
) {
    let RowData {
        limits,
        steps,
        support,
        arm_steps,
        arm_zmp,
        ..
    } = *rows;
    debug_assert_eq!(x0.len(), layout.nx());
    let n = layout.n;
    for (k, step) in steps.iter().enumerate().take(n) {
        if layout.arm {
            let st = &arm_steps[k];
            for j in 0..NXA {
                let measured: f64 = if k == 0 {
                    (0..NXA).map(|l| st.phi[(j, l)] * x0[l]).sum()
                } else {
                    0.0
                };
                b[layout.dyn_row(k, j)] = st.c[j] + measured;
            }
        } else {
            let (e_angvel, e_vel) = step.velocity_affine();
            for j in 0..3 {
                b[layout.dyn_row(k, RPY + j)] = 0.0;
                b[layout.dyn_row(k, POS + j)] = 0.0;
                b[layout.dyn_row(k, ANGVEL + j)] = e_angvel[j];
                b[layout.dyn_row(k, VEL + j)] = e_vel[j];
            }
        }
        if k == 0 && !layout.arm {
            // The known x_0 terms move to the right-hand side.
            for j in 0..NX {
                b[layout.dyn_row(0, j)] += x0[j];
            }
            let half_dt = 0.5 * step.dt_s;
            for r in 0..3 {
                let mut rate = 0.0;
                for c in 0..3 {
                    rate += step.rpy_rate_from_angvel[(r, c)] * x0[ANGVEL + c];
                }
                b[layout.dyn_row(0, RPY + r)] += half_dt * rate;
                b[layout.dyn_row(0, POS + r)] += half_dt * x0[VEL + r];
            }
        }
        for leg in 0..4 {
            let rhs: [f64; FORCE_ROWS_MAX] = if step.contact[leg] {
                [
                    0.0,
                    0.0,
                    0.0,
                    0.0,
                    limits.max_normal_n,
                    -limits.min_normal_n,
                ]
            } else {
                [INACTIVE_ROW_RHS; FORCE_ROWS_MAX]
            };
            for (r, v) in rhs.iter().enumerate().take(layout.force_rows_per_leg()) {
                b[layout.force_row(k, leg, r)] = *v;
            }
        }
    }
    if layout.support {
        for k in 1..=n {
            let poly = &support[k - 1];
            for e in 0..MAX_EDGES {
                b[layout.support_row(k, e)] = if poly.active[e] {
                    let normal = poly.normal[e];
                    // The ZMP's constant and its measured x_0 part move to the right-hand side.
                    let (zx, z0) = match arm_zmp.get(k - 1) {
                        Some(z) if layout.arm => (z.zx, z.z0),
                        _ => (ArmZmp::com().zx, Vector2::zeros()),
                    };
                    let measured = match layout.support_state(k) {
                        Some(_) => 0.0,
                        None => (0..layout.nx())
                            .map(|l| (normal.x * zx[(0, l)] + normal.y * zx[(1, l)]) * x0[l])
                            .sum(),
                    };
                    poly.offset_m[e] - support_margin_m - measured - normal.dot(&z0)
                } else {
                    INACTIVE_ROW_RHS
                };
            }
            b[layout.slack_row(k)] = 0.0;
        }
    }
}

/// Diagonal cost weights in variable order (the constant P is `2 diag(w)`).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CostWeights {
    pub state: [f64; NX],
    /// With the arm: the terminal weight of its joint deviations and rates at x_N (6 x 6,
    /// symmetric, in the state's order) \[1/rad^2, s/rad^2, s^2/rad^2\].
    pub arm: Option<SMatrix<f64, 6, 6>>,
    pub force: f64,
    pub slack_linear: f64,
    pub slack_quadratic: f64,
}

/// The constant, diagonal P (upper triangular CSC).
pub(crate) fn cost_matrix(layout: &Layout, w: &CostWeights) -> CscMatrix<f64> {
    let nv = layout.n_var();
    let mut diag = vec![0.0; nv];
    for k in 1..=layout.n {
        for j in 0..NX {
            diag[layout.x(k, j)] = 2.0 * w.state[j];
        }
    }
    for k in 0..layout.n {
        for leg in 0..4 {
            for c in 0..3 {
                diag[layout.u(k, leg, c)] = 2.0 * w.force;
            }
        }
    }
    if layout.support {
        for k in 1..=layout.n {
            diag[layout.slack(k)] = 2.0 * w.slack_quadratic;
        }
    }
    // Upper triangle by column: the diagonal, and with the arm the 6 x 6 block of x_N's arm.
    let mut colptr = Vec::with_capacity(nv + 1);
    let (mut rowval, mut nzval) = (Vec::with_capacity(nv), Vec::with_capacity(nv));
    colptr.push(0);
    for (col, d) in diag.iter().enumerate() {
        // The arm's weight is a terminal cost: on x_N only.
        let in_x_n = (layout.n - 1) * layout.nx() <= col && col < layout.n * layout.nx();
        let arm_block = match (&w.arm, layout.arm && in_x_n) {
            (Some(block), true) => {
                let j = col % layout.nx();
                (ARM_Q..ARM_Q + 6)
                    .contains(&j)
                    .then(|| (col - j, j - ARM_Q, block))
            }
            _ => None,
        };
        match arm_block {
            Some((stage_start, c, block)) => {
                for r in 0..=c {
                    rowval.push(stage_start + ARM_Q + r);
                    nzval.push(2.0 * block[(r, c)]);
                }
            }
            None => {
                rowval.push(col);
                nzval.push(*d);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(nv, nv, colptr, rowval, nzval)
}

/// Writes q from the state references `x_ref\[k - 1\]` (k in 1..=N) and force references
/// `u_ref\[k\]` (vertical force per leg, k in 0..N).
pub(crate) fn fill_linear_cost(
    layout: &Layout,
    w: &CostWeights,
    x_ref: &[[f64; NX]],
    u_ref_z: &[[f64; 4]],
    q: &mut [f64],
) {
    for k in 1..=layout.n {
        for j in 0..NX {
            q[layout.x(k, j)] = -2.0 * w.state[j] * x_ref[k - 1][j];
        }
    }
    for k in 0..layout.n {
        for leg in 0..4 {
            q[layout.u(k, leg, 0)] = 0.0;
            q[layout.u(k, leg, 1)] = 0.0;
            q[layout.u(k, leg, 2)] = -2.0 * w.force * u_ref_z[k][leg];
        }
    }
    if layout.support {
        for k in 1..=layout.n {
            q[layout.slack(k)] = w.slack_linear;
        }
    }
}
