//! Stage-wise primal-dual interior-point QP solver with a Riccati recursion per iteration.
//!
//! # Problem
//! The solver takes the MPC's QP exactly as it is handed to Clarabel (the same P, q, A, b and
//! cone sizes) and reads its stage structure from the roles of the variables:
//!
//! ```text
//! minimise   sum_k 1/2 z_k' H_k z_k + g_k' z_k          z_k = (u_k, x_k), stage k = 0..=N
//! subject to E_k x_{k+1} + M_k z_k = b_k                 (equality rows, k = 0..N-1)
//!            G_k z_k <= h_k                              (stage-local inequality rows)
//! ```
//!
//! `x_k` are the states of stage k (stage 0 has none: x_0 is data), `u_k` every other
//! variable of the stage (forces, slacks). The caller names the stage of the state and force
//! columns; any other column (a slack) takes the stage of the inequality rows it appears in.
//! An equality row belongs to the transition into the latest stage whose states it touches;
//! an inequality row to the one stage all its variables belong to. Anything else (a row
//! coupling two stages, P coupling two stages, a non-square or singular E_k) is rejected at
//! set-up with a message naming the row or column, so a new kind of stage-local row or cost
//! term needs no change here.
//!
//! # Method
//! Each solve first eliminates E_k (module `transition`; over the entries its pattern can fill
//! when E_k is upper triangular, as the MPC's are): `x_{k+1} = F_k z_k + c_k`.
//! The iterates stay on the dynamics: only u is free, x is simulated. Mehrotra's
//! predictor-corrector interior-point method on the inequality rows; the Newton system of each
//! iteration is an equality-constrained stage-wise QP with the stage Hessians
//! `H_k + G_k' W_k G_k` (W the ratio of duals to slacks), solved by one backward Riccati
//! recursion (one Cholesky factorisation of the input block per stage) and two cheap
//! vector passes (predictor and corrector). Cost per iteration O(N). Rows whose coefficients
//! are all zero in a solve (disabled force rows of swing legs, inactive support edges) are
//! left out of that solve, and so are, from the factorisation and the vector passes, inputs
//! that nothing couples in a solve (a swing leg's forces: zero columns in the dynamics and in
//! every live row, a diagonal cost): each has a 1 x 1 Newton system of its own. The passes
//! over a row visit only its coefficients that are non-zero in the solve.
//!
//! The factorisation, the vector passes and the re-simulation of the states (module
//! `kernels`) are written once over the state count as a type: compiled for the MPC's 12
//! states and the arm-aware MPC's 18 when every stage after the first has them (and, on x86-64
//! processors with AVX2, for AVX2), so their loops over states have known lengths and their
//! sums over inputs stay in registers; any other problem (up to 64 states per stage) runs the
//! same code with run-time sizes, to the bit the same results.
//!
//! Warm start ([`RiccatiSolver::solve_from`]): the caller hands a start point in the QP's
//! order (the MPC: its previous answer advanced by the steps elapsed). Its inputs are taken
//! (the states simulated from them), its slacks and duals floored at [`WARM_FLOOR`]; a row
//! that is live now but has no slack and dual in the point (a leg that lands, a support edge
//! that appears) makes the point unusable and the solve starts cold. A warm solve that has not
//! converged after [`WARM_MAX_ITER`] iterations (or stops early) is repeated from the cold
//! start within the same call, so a warm start never makes a solve fail that the cold start
//! solves.
//!
//! Termination (all three): inequality residual `|G z + s - h|_inf <= tol (1 + |h|_inf)`,
//! reduced gradient of the Lagrangian (the costates eliminated by a backward pass)
//! `<= tol (1 + |g|_inf)`, and complementarity gap `s' lambda <= tol max(1, |objective|)`.
//! A solve that stops early (iteration limit; near convergence, iterates that degrade or a
//! step that is not finite, which very tight tolerances provoke: lambda / s then exceeds what
//! the factorisation resolves) returns the best iterate, as almost solved if it meets the
//! reduced tolerance 5e-5, else as failed.
//!
//! All buffers are sized at set-up: a solve does not allocate.

use std::time::Instant;

mod kernels;
mod transition;

use kernels::{Kernels, MAX_STATES};

/// Fraction of the largest feasible step taken (keeps slacks and duals strictly positive).
/// Larger fractions took more iterations and hit the iteration limit (docs/benchmarks.md,
/// "The Riccati backend's constants").
const STEP_FRACTION: f64 = 0.99;
/// Smallest initial slack of a row (the duals start at 1): the value that needs the fewest
/// iterations on the recorded MPC sequences (docs/benchmarks.md, "The Riccati backend's
/// constants").
const INITIAL_SLACK_MIN: f64 = 0.1;
/// Reduced tolerance: a solve that stops early (iteration limit, numerical trouble) at a
/// point meeting it is "almost solved" (the value of Clarabel's reduced gap tolerance).
const REDUCED_TOL: f64 = 5e-5;
/// Near convergence (best merit within the reduced tolerance), an iterate whose merit
/// (largest scaled residual) is this many times the best so far ends the solve (with the
/// best iterate).
const DEGRADATION: f64 = 1e3;
/// Smallest Cholesky pivot of the Newton system, relative to its diagonal entry.
const PIVOT_FLOOR_REL: f64 = 1e-13;
/// A pivot of E_k smaller than this (relative to its row's largest entry) means E_k is singular.
const PIVOT_MIN: f64 = 1e-12;
/// Iteration limit of a warm solve (a warm start that needs more is no better than the cold
/// one, which follows).
const WARM_MAX_ITER: u32 = 15;
/// Smallest slack and dual of a warm start: a converged point sits on the boundary of the
/// active rows, which a changed problem moves; the floor gives the first steps room. 1e-3
/// needs the fewest iterations on the recorded MPC sequences (docs/benchmarks.md, "Warm
/// start and the swing legs' forces").
const WARM_FLOOR: f64 = 1e-3;

/// A start point for [`RiccatiSolver::solve_from`] in the QP's order: every variable, and the
/// slack and dual of every inequality row (indexed from the first inequality row). A row that
/// is live in the loaded problem but has no positive finite slack and dual here (no
/// counterpart in the solve the point comes from) makes the point unusable: the solve starts
/// cold.
#[derive(Debug, Clone, Copy)]
pub(crate) struct WarmPoint<'a> {
    pub z: &'a [f64],
    pub s: &'a [f64],
    pub lam: &'a [f64],
}

/// How a solve started.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Start {
    Cold,
    Warm,
    /// The warm solve did not reach the tolerance; the cold one followed.
    WarmThenCold,
}

/// The role of a QP variable in the stage structure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum VarRole {
    /// State component `index` of stage `stage` (1..=N).
    State { stage: usize, index: usize },
    /// An input of stage `stage` (0..=N): forces and any other non-state variable.
    Input { stage: usize },
}

/// Iteration limits and tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct RiccatiSettings {
    pub max_iter: u32,
    pub tol: f64,
    pub time_limit_s: Option<f64>,
}

/// Outcome of one solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RiccatiStatus {
    Solved,
    /// Stopped (iteration limit, numerical trouble) at a point that meets the reduced
    /// tolerances.
    AlmostSolved,
    Failed(&'static str),
}

/// Where an entry of A goes.
#[derive(Debug, Clone, Copy)]
enum Dest {
    /// Augmented dynamics matrix `[E | M | b]` of transition `k`, flat index.
    Dyn { k: usize, idx: usize },
    /// Inequality matrix G of stage `k`, flat index.
    Ineq { k: usize, idx: usize },
}

/// One stage: sizes, data, iterate and factorisation, all sized at set-up.
#[derive(Debug, Clone, Default)]
struct Stage {
    /// Inputs (first in z_k), states, inequality rows.
    nu: usize,
    nx: usize,
    m: usize,
    /// Hessian of z_k (nv x nv, row-major) from P, constant, and its non-zeros `(i, j, value)`.
    h: Vec<f64>,
    h_nz: Vec<(usize, usize, f64)>,
    /// Linear cost of z_k.
    g: Vec<f64>,
    /// Inequality rows G (m x nv) and right-hand sides.
    gm: Vec<f64>,
    hr: Vec<f64>,
    /// Structural non-zeros of each row of G: `gnz[gnz_start[i]..gnz_start[i + 1]]`.
    gnz_start: Vec<usize>,
    gnz: Vec<usize>,
    /// The columns of each row whose coefficient is not zero in this solve (a subset of the
    /// structural ones: a swing leg's forces drop out): `vnz[vnz_start[i]..vnz_start[i + 1]]`.
    vnz_start: Vec<usize>,
    vnz: Vec<usize>,
    /// Rows with a non-zero coefficient in this solve, and the same as a mask.
    live: Vec<usize>,
    is_live: Vec<bool>,
    /// Inputs coupled to anything in this solve (a non-zero column of F or of a live row, or an
    /// off-diagonal entry of H): the Riccati recursion factorises these only. The others have
    /// a diagonal Newton system of their own (a swing leg's forces).
    act: Vec<usize>,
    /// Per input: whether H has an off-diagonal entry in its row (constant).
    h_coupled: Vec<bool>,
    /// `[E | M | b]` of the transition into stage k + 1 (nx1 x (nx1 + nv + 1)) as loaded
    /// (empty at N), and its copy reduced by the elimination.
    aug_raw: Vec<f64>,
    aug: Vec<f64>,
    /// The structure of `[E | M | b]` for its elimination.
    transition: transition::Pattern,
    /// States of stage k + 1 (0 at N).
    nx1: usize,
    /// `x_{k+1} = F z_k + c`: F by columns (column j at `fc[j * nx1..(j + 1) * nx1]`), and
    /// its non-zeros per column.
    fc: Vec<f64>,
    c: Vec<f64>,
    fcol_start: Vec<usize>,
    fcol_row: Vec<usize>,
    fcol_val: Vec<f64>,
    /// Iterate and step.
    z: Vec<f64>,
    dz: Vec<f64>,
    /// The best iterate so far.
    z_best: Vec<f64>,
    s_best: Vec<f64>,
    lam_best: Vec<f64>,
    s: Vec<f64>,
    lam: Vec<f64>,
    ds: Vec<f64>,
    dlam: Vec<f64>,
    ds_aff: Vec<f64>,
    dlam_aff: Vec<f64>,
    /// Inequality residual G z + s - h and complementarity target.
    ri: Vec<f64>,
    rc: Vec<f64>,
    /// Weights of the rows in the Newton system (lambda / s).
    wv: Vec<f64>,
    /// Gradient of the Lagrangian H z + g + G' lambda.
    rd: Vec<f64>,
    /// Right-hand side of the Newton QP.
    gh: Vec<f64>,
    /// Factorisation: reduced Hessian (nv x nv), Cholesky factor of its input block, Y =
    /// L^-1 H_ux, the cost-to-go P (nx x nx) and the vector parts.
    hw: Vec<f64>,
    pf: Vec<f64>,
    l: Vec<f64>,
    y: Vec<f64>,
    p: Vec<f64>,
    lv: Vec<f64>,
    pv: Vec<f64>,
    tmp: Vec<f64>,
}

impl Stage {
    fn nv(&self) -> usize {
        self.nu + self.nx
    }
}

/// The solver; see the module documentation.
#[derive(Debug, Clone)]
pub(crate) struct RiccatiSolver {
    settings: RiccatiSettings,
    stages: Vec<Stage>,
    /// Per variable: stage and index in z_k.
    var_place: Vec<(usize, usize)>,
    /// Per row of A: stage (transition for equality rows) and local row.
    row_place: Vec<(usize, usize)>,
    n_eq: usize,
    /// Per non-zero of A (CSC order): destination.
    a_dest: Vec<Dest>,
    iterations: u32,
    objective: f64,
    start: Start,
    /// Which instance of the kernels runs.
    kernels: Kernels,
}

/// The QP's sparse data in Clarabel's CSC form (A and the upper triangle of P).
pub(crate) struct CscView<'a> {
    pub n_rows: usize,
    pub n_cols: usize,
    pub colptr: &'a [usize],
    pub rowval: &'a [usize],
    pub nzval: &'a [f64],
}

impl CscView<'_> {
    fn entries(&self) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        (0..self.n_cols).flat_map(move |col| {
            (self.colptr[col]..self.colptr[col + 1]).map(move |nz| (self.rowval[nz], col, nz))
        })
    }
}

impl RiccatiSolver {
    /// Reads the stage structure from the pattern of A (the first `n_eq` rows are
    /// equalities, the rest `<=` rows), the constant P and the known variable roles
    /// (`None`: inferred from the inequality rows). `n_stages` = N + 1.
    pub fn new(
        n_stages: usize,
        known: &[Option<VarRole>],
        a: &CscView,
        n_eq: usize,
        p: &CscView,
        settings: RiccatiSettings,
    ) -> Result<Self, String> {
        let n_var = a.n_cols;
        if known.len() != n_var || p.n_cols != n_var {
            return Err(format!(
                "{} variable roles and a P of {} columns for {n_var} variables",
                known.len(),
                p.n_cols
            ));
        }
        let mut rows: Vec<Vec<usize>> = vec![Vec::new(); a.n_rows];
        for (row, col, _) in a.entries() {
            rows[row].push(col);
        }
        let stage_of = |r: &VarRole| match *r {
            VarRole::State { stage, .. } | VarRole::Input { stage } => stage,
        };
        // Roles of the remaining columns from the inequality rows they appear in.
        let mut roles: Vec<Option<VarRole>> = known.to_vec();
        loop {
            let mut changed = false;
            for cols in rows.iter().skip(n_eq) {
                let stage = cols
                    .iter()
                    .filter_map(|&c| roles[c].as_ref().map(stage_of))
                    .max();
                if let Some(stage) = stage {
                    for &c in cols {
                        if roles[c].is_none() {
                            roles[c] = Some(VarRole::Input { stage });
                            changed = true;
                        }
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let roles: Vec<VarRole> = roles
            .iter()
            .enumerate()
            .map(|(c, r)| r.ok_or(format!("column {c}: no stage (not in any stage-local row)")))
            .collect::<Result<_, _>>()?;
        for r in &roles {
            if stage_of(r) >= n_stages {
                return Err(format!(
                    "a variable of stage {} beyond N = {}",
                    stage_of(r),
                    n_stages - 1
                ));
            }
        }
        // Sizes and places in z_k: inputs first (column order), then states by index.
        let mut nu = vec![0usize; n_stages];
        let mut nx = vec![0usize; n_stages];
        for r in &roles {
            match *r {
                VarRole::Input { stage } => nu[stage] += 1,
                VarRole::State { stage, index } => nx[stage] = nx[stage].max(index + 1),
            }
        }
        let mut next_u = vec![0usize; n_stages];
        let var_place: Vec<(usize, usize)> = roles
            .iter()
            .map(|r| match *r {
                VarRole::Input { stage } => {
                    next_u[stage] += 1;
                    (stage, next_u[stage] - 1)
                }
                VarRole::State { stage, index } => (stage, nu[stage] + index),
            })
            .collect();
        if nx[0] != 0 {
            return Err("stage 0 must not have state variables (x_0 is data)".into());
        }
        if let Some((k, &n)) = nx.iter().enumerate().find(|(_, &n)| n > MAX_STATES) {
            return Err(format!(
                "stage {k} has {n} states, more than the {MAX_STATES} the solver handles"
            ));
        }
        // Rows: transitions and stage-local inequalities.
        let mut row_place = vec![(0usize, 0usize); a.n_rows];
        let mut n_dyn_rows = vec![0usize; n_stages];
        let mut m = vec![0usize; n_stages];
        for (row, cols) in rows.iter().enumerate() {
            if row < n_eq {
                let target = cols
                    .iter()
                    .filter_map(|&c| match roles[c] {
                        VarRole::State { stage, .. } => Some(stage),
                        VarRole::Input { .. } => None,
                    })
                    .max()
                    .filter(|&t| t >= 1)
                    .ok_or(format!(
                        "equality row {row}: touches no state of stage 1..=N"
                    ))?;
                for &c in cols {
                    let ok = match roles[c] {
                        VarRole::State { stage, .. } => stage == target || stage + 1 == target,
                        VarRole::Input { stage } => stage + 1 == target,
                    };
                    if !ok {
                        return Err(format!(
                            "equality row {row}: column {c} is not in stage {} or {target}",
                            target - 1
                        ));
                    }
                }
                row_place[row] = (target - 1, n_dyn_rows[target - 1]);
                n_dyn_rows[target - 1] += 1;
            } else {
                let stage = cols.iter().map(|&c| stage_of(&roles[c])).max().unwrap_or(0);
                if let Some(&c) = cols.iter().find(|&&c| stage_of(&roles[c]) != stage) {
                    return Err(format!(
                        "inequality row {row}: column {c} is not in the row's stage {stage}"
                    ));
                }
                row_place[row] = (stage, m[stage]);
                m[stage] += 1;
            }
        }
        for k in 0..n_stages - 1 {
            if n_dyn_rows[k] != nx[k + 1] {
                return Err(format!(
                    "transition {k} -> {}: {} equality rows for {} states",
                    k + 1,
                    n_dyn_rows[k],
                    nx[k + 1]
                ));
            }
        }
        if n_dyn_rows[n_stages - 1] != 0 {
            return Err("equality rows after the last stage".into());
        }
        let mut stages: Vec<Stage> = (0..n_stages)
            .map(|k| {
                let nv = nu[k] + nx[k];
                let nx1 = if k + 1 < n_stages { nx[k + 1] } else { 0 };
                let nxp = nx[k];
                Stage {
                    nu: nu[k],
                    nx: nx[k],
                    m: m[k],
                    h: vec![0.0; nv * nv],
                    h_nz: Vec::new(),
                    g: vec![0.0; nv],
                    gm: vec![0.0; m[k] * nv],
                    hr: vec![0.0; m[k]],
                    gnz_start: vec![0; m[k] + 1],
                    gnz: Vec::new(),
                    vnz_start: vec![0; m[k] + 1],
                    vnz: Vec::new(),
                    live: Vec::with_capacity(m[k]),
                    is_live: vec![false; m[k]],
                    act: Vec::with_capacity(nu[k]),
                    h_coupled: vec![false; nu[k]],
                    aug_raw: vec![0.0; nx1 * (nx1 + nv + 1)],
                    aug: vec![0.0; nx1 * (nx1 + nv + 1)],
                    transition: transition::Pattern::default(),
                    nx1,
                    fc: vec![0.0; nx1 * nv],
                    c: vec![0.0; nx1],
                    fcol_start: vec![0; nv + 1],
                    fcol_row: vec![0; nx1 * nv],
                    fcol_val: vec![0.0; nx1 * nv],
                    z: vec![0.0; nv],
                    dz: vec![0.0; nv],
                    z_best: vec![0.0; nv],
                    s_best: vec![0.0; m[k]],
                    lam_best: vec![0.0; m[k]],
                    s: vec![0.0; m[k]],
                    lam: vec![0.0; m[k]],
                    ds: vec![0.0; m[k]],
                    dlam: vec![0.0; m[k]],
                    ds_aff: vec![0.0; m[k]],
                    dlam_aff: vec![0.0; m[k]],
                    ri: vec![0.0; m[k]],
                    rc: vec![0.0; m[k]],
                    wv: vec![0.0; m[k]],
                    rd: vec![0.0; nv],
                    gh: vec![0.0; nv],
                    hw: vec![0.0; nv * nv],
                    pf: vec![0.0; nx1 * nv],
                    l: vec![0.0; nu[k] * nu[k]],
                    y: vec![0.0; nu[k] * nxp],
                    p: vec![0.0; nxp * nxp],
                    lv: vec![0.0; nu[k]],
                    pv: vec![0.0; nxp],
                    tmp: vec![0.0; nx1.max(nv)],
                }
            })
            .collect();
        // Structural pattern of the inequality rows.
        let mut row_cols: Vec<Vec<Vec<usize>>> = m.iter().map(|&mk| vec![Vec::new(); mk]).collect();
        let mut a_dest = Vec::with_capacity(a.nzval.len());
        for (row, col, _) in a.entries() {
            let (k, r) = row_place[row];
            let (vs, vi) = var_place[col];
            if row < n_eq {
                let st = &stages[k];
                let width = st.nx1 + st.nv() + 1;
                let j = if vs == k + 1 {
                    vi - nu[k + 1]
                } else {
                    st.nx1 + vi
                };
                a_dest.push(Dest::Dyn {
                    k,
                    idx: r * width + j,
                });
            } else {
                let nv = stages[k].nv();
                row_cols[k][r].push(vi);
                a_dest.push(Dest::Ineq {
                    k,
                    idx: r * nv + vi,
                });
            }
        }
        let mut dyn_entries: Vec<Vec<usize>> = vec![Vec::new(); n_stages];
        for dest in &a_dest {
            if let Dest::Dyn { k, idx } = *dest {
                dyn_entries[k].push(idx);
            }
        }
        for (st, entries) in stages.iter_mut().zip(dyn_entries) {
            let width = st.nx1 + st.nv() + 1;
            st.transition = transition::Pattern::new(st.nx1, width, entries);
        }
        for (st, rc) in stages.iter_mut().zip(&row_cols) {
            for (i, cols) in rc.iter().enumerate() {
                st.gnz.extend_from_slice(cols);
                st.gnz_start[i + 1] = st.gnz.len();
            }
            st.vnz.reserve_exact(st.gnz.len());
        }
        // Constant Hessian.
        for (row, col, nz) in p.entries() {
            let (si, vi) = var_place[row];
            let (sj, vj) = var_place[col];
            if si != sj {
                return Err(format!(
                    "P couples column {row} (stage {si}) and {col} (stage {sj})"
                ));
            }
            let st = &mut stages[si];
            let nv = st.nv();
            st.h[vi * nv + vj] = p.nzval[nz];
            st.h[vj * nv + vi] = p.nzval[nz];
        }
        for st in &mut stages {
            let nv = st.nv();
            for i in 0..nv {
                for j in 0..nv {
                    if st.h[i * nv + j] != 0.0 {
                        st.h_nz.push((i, j, st.h[i * nv + j]));
                        if i != j && i < st.nu {
                            st.h_coupled[i] = true;
                        }
                    }
                }
            }
        }
        let kernels = Kernels::for_states(&nx[1..]);
        Ok(Self {
            settings,
            stages,
            var_place,
            row_place,
            n_eq,
            a_dest,
            iterations: 0,
            objective: 0.0,
            start: Start::Cold,
            kernels,
        })
    }

    /// Iterations of the last solve.
    pub fn iterations(&self) -> u32 {
        self.iterations
    }

    /// Changes the iteration limit.
    pub fn set_max_iter(&mut self, max_iter: u32) {
        self.settings.max_iter = max_iter;
    }

    /// Loads the values of A (same pattern as at set-up), q and b, and eliminates E_k.
    /// Returns an error when an E_k is singular.
    pub fn load(&mut self, a_nzval: &[f64], q: &[f64], b: &[f64]) -> Result<(), &'static str> {
        for (dest, &v) in self.a_dest.iter().zip(a_nzval) {
            match *dest {
                Dest::Dyn { k, idx } => self.stages[k].aug_raw[idx] = v,
                Dest::Ineq { k, idx } => self.stages[k].gm[idx] = v,
            }
        }
        for (&(k, i), &v) in self.var_place.iter().zip(q) {
            self.stages[k].g[i] = v;
        }
        for (row, &v) in b.iter().enumerate() {
            let (k, r) = self.row_place[row];
            let st = &mut self.stages[k];
            if row < self.n_eq {
                let width = st.nx1 + st.nv() + 1;
                st.aug_raw[r * width + width - 1] = v;
            } else {
                st.hr[r] = v;
            }
        }
        for st in &mut self.stages {
            st.live.clear();
            st.vnz.clear();
            let nv = st.nu + st.nx;
            for i in 0..st.m {
                let nz = &st.gnz[st.gnz_start[i]..st.gnz_start[i + 1]];
                st.vnz
                    .extend(nz.iter().filter(|&&j| st.gm[i * nv + j] != 0.0));
                let live = st.vnz.len() > st.vnz_start[i];
                st.vnz_start[i + 1] = st.vnz.len();
                st.is_live[i] = live;
                if live {
                    st.live.push(i);
                } else if st.hr[i] < 0.0 {
                    return Err("infeasible");
                }
            }
            transition::eliminate(st)?;
            st.act.clear();
            let nv = st.nu + st.nx;
            for j in 0..st.nu {
                let coupled = st.h_coupled[j]
                    || !above(st.h[j * nv + j], 0.0)
                    || st.fcol_start[j + 1] > st.fcol_start[j]
                    || st.live.iter().any(|&i| st.gm[i * nv + j] != 0.0);
                if coupled {
                    st.act.push(j);
                }
            }
        }
        Ok(())
    }

    /// Writes the last solve's variables in the QP's column order.
    pub fn write_solution(&self, z: &mut [f64]) {
        for (zi, &(k, i)) in z.iter_mut().zip(&self.var_place) {
            *zi = self.stages[k].z[i];
        }
    }

    /// Writes the last solve's slacks and duals of the inequality rows (indexed from the first
    /// inequality row); NaN for rows that were not live.
    pub fn write_duals(&self, s: &mut [f64], lam: &mut [f64]) {
        for (row, &(k, i)) in self.row_place.iter().enumerate().skip(self.n_eq) {
            let st = &self.stages[k];
            let r = row - self.n_eq;
            if st.is_live[i] {
                s[r] = st.s[i];
                lam[r] = st.lam[i];
            } else {
                s[r] = f64::NAN;
                lam[r] = f64::NAN;
            }
        }
    }

    /// Sets the iterate to `w` (inputs; the states are simulated; slacks and duals at least
    /// [`WARM_FLOOR`]). False, with the iterate unspecified, when a live row has no slack and
    /// dual in `w`.
    fn warm_point(&mut self, w: &WarmPoint) -> bool {
        for (row, &(k, i)) in self.row_place.iter().enumerate().skip(self.n_eq) {
            let st = &mut self.stages[k];
            if !st.is_live[i] {
                continue;
            }
            let r = row - self.n_eq;
            let (s, lam) = (w.s[r], w.lam[r]);
            if !(s > 0.0 && lam > 0.0 && s.is_finite() && lam.is_finite()) {
                return false;
            }
            st.s[i] = s.max(WARM_FLOOR);
            st.lam[i] = lam.max(WARM_FLOOR);
        }
        for (&(k, i), &v) in self.var_place.iter().zip(w.z) {
            let st = &mut self.stages[k];
            if i < st.nu {
                st.z[i] = if v.is_finite() { v } else { 0.0 };
            }
        }
        self.simulate();
        true
    }

    /// Solves the loaded problem from the cold start.
    #[cfg(test)]
    pub fn solve(&mut self) -> RiccatiStatus {
        self.solve_from(None)
    }

    /// Solves the loaded problem, from `warm` when given and usable (see [`WarmPoint`]),
    /// otherwise from the cold start. A warm solve that does not reach the tolerance is
    /// repeated from the cold start in the same call; [`Self::iterations`] counts both.
    pub fn solve_from(&mut self, warm: Option<WarmPoint>) -> RiccatiStatus {
        let start = Instant::now();
        self.iterations = 0;
        self.start = Start::Cold;
        if let Some(w) = warm {
            if self.warm_point(&w) {
                let limit = self.settings.max_iter.min(WARM_MAX_ITER);
                let status = self.iterate(start, limit);
                if status == RiccatiStatus::Solved {
                    self.start = Start::Warm;
                    return status;
                }
                self.start = Start::WarmThenCold;
            }
        }
        let warm_iterations = self.iterations;
        if let Err(reason) = self.initial_point() {
            return RiccatiStatus::Failed(reason);
        }
        self.iterate(start, warm_iterations + self.settings.max_iter)
    }

    /// How the last solve started.
    pub fn start(&self) -> Start {
        self.start
    }

    /// Interior-point iterations from the current point until the tolerance is met or
    /// `iteration_limit` (counted with the iterations already made in this call) is reached.
    fn iterate(&mut self, start: Instant, iteration_limit: u32) -> RiccatiStatus {
        let m_live: usize = self.stages.iter().map(|s| s.live.len()).sum();
        let (h_norm, g_norm) = self.data_norms();
        let mut best_merit = f64::INFINITY;
        loop {
            let (ri_max, rd_max, gap) = self.residuals();
            self.objective = self.objective_value();
            // The largest residual relative to its tolerance scale: tolerance 1 would be met.
            // (`f64::max` skips NaN: a non-finite iterate shows in the gap or the objective.)
            let merit = if gap.is_finite() && self.objective.is_finite() {
                (ri_max / (1.0 + h_norm))
                    .max(rd_max / (1.0 + g_norm))
                    .max(gap / self.objective.abs().max(1.0))
            } else {
                f64::NAN
            };
            if merit <= self.settings.tol {
                return RiccatiStatus::Solved;
            }
            if merit < best_merit {
                best_merit = merit;
                self.save_best();
            }
            // Stops early with the best iterate so far: almost solved if that meets the
            // reduced tolerance. Tight tolerances push lambda / s past what the
            // factorisation resolves; the iterates then degrade (or turn non-finite).
            let stop = |this: &mut Self, reason| {
                this.restore_best();
                if best_merit <= REDUCED_TOL.max(this.settings.tol) {
                    RiccatiStatus::AlmostSolved
                } else {
                    RiccatiStatus::Failed(reason)
                }
            };
            if !merit.is_finite() || (best_merit <= REDUCED_TOL && merit > DEGRADATION * best_merit)
            {
                return stop(self, "numerical error");
            }
            if self.iterations >= iteration_limit {
                return stop(self, "iteration limit");
            }
            if let Some(limit) = self.settings.time_limit_s {
                if start.elapsed().as_secs_f64() > limit {
                    return RiccatiStatus::Failed("time limit");
                }
            }
            self.iterations += 1;
            if m_live == 0 {
                // No inequality: one Newton step is the solution.
                if self.factorise_newton().is_err() {
                    return stop(self, "numerical error");
                }
                self.newton_direction(false, 0.0);
                self.take_step(1.0);
                continue;
            }
            let mu = gap / m_live as f64;
            if self.factorise_newton().is_err() {
                // Tight tolerances push lambda / s past what the factorisation resolves.
                return stop(self, "numerical error");
            }
            // Predictor (affine scaling).
            let alpha_aff = self.newton_direction(false, 0.0);
            if alpha_aff.is_nan() {
                return stop(self, "numerical error");
            }
            let mut gap_aff = 0.0;
            for st in &mut self.stages {
                for &i in &st.live {
                    gap_aff +=
                        (st.s[i] + alpha_aff * st.ds[i]) * (st.lam[i] + alpha_aff * st.dlam[i]);
                    st.ds_aff[i] = st.ds[i];
                    st.dlam_aff[i] = st.dlam[i];
                }
            }
            let sigma = (gap_aff / gap).clamp(0.0, 1.0).powi(3);
            // Corrector and centring.
            // (`f64::min` would turn a NaN step into 1.)
            let alpha_max = self.newton_direction(true, sigma * mu);
            if alpha_max.is_nan() {
                return stop(self, "numerical error");
            }
            let alpha = (STEP_FRACTION * alpha_max).min(1.0);
            self.take_step(alpha);
        }
    }

    /// `|h|_inf` and `|g|_inf` of the live data.
    fn data_norms(&self) -> (f64, f64) {
        let mut hn: f64 = 0.0;
        let mut gn: f64 = 0.0;
        for st in &self.stages {
            for &i in &st.live {
                hn = hn.max(st.hr[i].abs());
            }
            for v in &st.g {
                gn = gn.max(v.abs());
            }
        }
        (hn, gn)
    }

    /// Objective of the current iterate.
    fn objective_value(&self) -> f64 {
        let mut obj = 0.0;
        for st in &self.stages {
            for (i, j, v) in &st.h_nz {
                obj += 0.5 * v * st.z[*i] * st.z[*j];
            }
            obj += st.g.iter().zip(&st.z).map(|(a, b)| a * b).sum::<f64>();
        }
        obj
    }

    /// Start: the minimiser of the cost plus `1/2 |G z - h|^2` on the dynamics, then the
    /// slacks `max(h - G z, INITIAL_SLACK_MIN)` and unit duals.
    fn initial_point(&mut self) -> Result<(), &'static str> {
        for st in &mut self.stages {
            st.z.iter_mut().for_each(|v| *v = 0.0);
            for &i in &st.live {
                st.s[i] = 1.0;
                st.lam[i] = 1.0;
            }
        }
        for st in &mut self.stages {
            st.wv.iter_mut().for_each(|w| *w = 1.0);
        }
        self.factorise().map_err(|_| "numerical error")?;
        for st in &mut self.stages {
            let nv = st.nv();
            st.gh.copy_from_slice(&st.g);
            for &i in &st.live {
                for &j in &st.vnz[st.vnz_start[i]..st.vnz_start[i + 1]] {
                    st.gh[j] -= st.gm[i * nv + j] * st.hr[i];
                }
            }
        }
        self.solve_vectors(true);
        for st in &mut self.stages {
            st.z.copy_from_slice(&st.dz);
            let nv = st.nv();
            for &i in &st.live {
                let gz = row_dot(st, i, &st.z, nv);
                st.s[i] = (st.hr[i] - gz).max(INITIAL_SLACK_MIN);
                st.lam[i] = 1.0;
            }
        }
        self.simulate();
        Ok(())
    }

    /// Keeps the current iterate as the best so far.
    fn save_best(&mut self) {
        for st in &mut self.stages {
            st.z_best.copy_from_slice(&st.z);
            st.s_best.copy_from_slice(&st.s);
            st.lam_best.copy_from_slice(&st.lam);
        }
    }

    /// Returns to the best iterate and its objective.
    fn restore_best(&mut self) {
        for st in &mut self.stages {
            st.z.copy_from_slice(&st.z_best);
            st.s.copy_from_slice(&st.s_best);
            st.lam.copy_from_slice(&st.lam_best);
        }
        self.objective = self.objective_value();
    }

    /// Re-simulates the states from the inputs (removes round-off drift from the dynamics).
    fn simulate(&mut self) {
        self.kernels.simulate(&mut self.stages)
    }

    /// Residuals at the current iterate: `max |G z + s - h|`, max reduced gradient, gap.
    fn residuals(&mut self) -> (f64, f64, f64) {
        let mut ri_max: f64 = 0.0;
        let mut gap = 0.0;
        for st in &mut self.stages {
            let nv = st.nv();
            st.rd.copy_from_slice(&st.g);
            for &(i, j, v) in &st.h_nz {
                st.rd[i] += v * st.z[j];
            }
            for idx in 0..st.live.len() {
                let i = st.live[idx];
                let gz = row_dot(st, i, &st.z, nv);
                st.ri[i] = gz + st.s[i] - st.hr[i];
                ri_max = ri_max.max(st.ri[i].abs());
                gap += st.s[i] * st.lam[i];
                for e in st.vnz_start[i]..st.vnz_start[i + 1] {
                    let j = st.vnz[e];
                    st.rd[j] += st.gm[i * nv + j] * st.lam[i];
                }
            }
        }
        // Reduced gradient: costates from a backward pass.
        let mut rd_max: f64 = 0.0;
        let n = self.stages.len();
        for k in (0..n).rev() {
            let (head, tail) = self.stages.split_at_mut(k + 1);
            let st = &mut head[k];
            let nv = st.nv();
            st.tmp[..nv].copy_from_slice(&st.rd);
            if k + 1 < n {
                let next = &tail[0];
                // pi_k = the state part of the next stage's total gradient.
                let pi = &next.tmp[next.nu..next.nu + st.nx1];
                for j in 0..nv {
                    for e in st.fcol_start[j]..st.fcol_start[j + 1] {
                        st.tmp[j] += st.fcol_val[e] * pi[st.fcol_row[e]];
                    }
                }
            }
            for j in 0..st.nu {
                rd_max = rd_max.max(st.tmp[j].abs());
            }
        }
        (ri_max, rd_max, gap)
    }

    /// Factorises the Newton system at the current iterate (W = lambda / s).
    fn factorise_newton(&mut self) -> Result<(), ()> {
        for st in &mut self.stages {
            for &i in &st.live {
                st.wv[i] = st.lam[i] / st.s[i];
            }
        }
        self.factorise()
    }

    /// The factorisation of the Newton system with the set-up's [`Kernels`].
    fn factorise(&mut self) -> Result<(), ()> {
        self.kernels.factorise(&mut self.stages)
    }

    /// The vector passes of the Newton system with the set-up's [`Kernels`].
    fn solve_vectors(&mut self, affine: bool) {
        self.kernels.solve_vectors(&mut self.stages, affine)
    }

    /// Newton direction for the complementarity target `s lambda (+ ds_aff dlam_aff) - target`,
    /// and the largest step along it ([`Self::row_steps`]).
    fn newton_direction(&mut self, corrector: bool, target: f64) -> f64 {
        for st in &mut self.stages {
            let nv = st.nv();
            st.gh.copy_from_slice(&st.rd);
            for idx in 0..st.live.len() {
                let i = st.live[idx];
                let mut rc = st.s[i] * st.lam[i] - target;
                if corrector {
                    rc += st.ds_aff[i] * st.dlam_aff[i];
                }
                st.rc[i] = rc;
                let w = (st.lam[i] * st.ri[i] - rc) / st.s[i];
                for e in st.vnz_start[i]..st.vnz_start[i + 1] {
                    let j = st.vnz[e];
                    st.gh[j] += st.gm[i * nv + j] * w;
                }
            }
        }
        self.solve_vectors(false);
        self.row_steps()
    }

    /// ds and dlam of the rows for the step dz (residuals ri, complementarity target rc), and
    /// the largest step in (0, 1] keeping s and lambda non-negative; NaN when the step is not
    /// finite.
    fn row_steps(&mut self) -> f64 {
        let mut alpha: f64 = 1.0;
        let mut sum = 0.0;
        for st in &mut self.stages {
            let nv = st.nv();
            sum += st.dz.iter().sum::<f64>();
            for idx in 0..st.live.len() {
                let i = st.live[idx];
                let gdz = row_dot(st, i, &st.dz, nv);
                let ds = -st.ri[i] - gdz;
                let dlam = (st.lam[i] * st.ri[i] - st.rc[i] + st.lam[i] * gdz) / st.s[i];
                st.ds[i] = ds;
                st.dlam[i] = dlam;
                sum += ds + dlam;
                if ds < 0.0 {
                    alpha = alpha.min(-st.s[i] / ds);
                }
                if dlam < 0.0 {
                    alpha = alpha.min(-st.lam[i] / dlam);
                }
            }
        }
        if sum.is_finite() {
            alpha
        } else {
            f64::NAN
        }
    }

    fn take_step(&mut self, alpha: f64) {
        for st in &mut self.stages {
            for j in 0..st.nu {
                st.z[j] += alpha * st.dz[j];
            }
            for &i in &st.live {
                st.s[i] += alpha * st.ds[i];
                st.lam[i] += alpha * st.dlam[i];
            }
        }
        self.simulate();
    }
}

/// `a > b`, false when either is NaN.
fn above(a: f64, b: f64) -> bool {
    a > b
}

/// `G_i . v` over the row's non-zeros in this solve.
fn row_dot(st: &Stage, i: usize, v: &[f64], nv: usize) -> f64 {
    st.vnz[st.vnz_start[i]..st.vnz_start[i + 1]]
        .iter()
        .map(|&j| st.gm[i * nv + j] * v[j])
        .sum()
}

#[cfg(test)]
mod tests {
    use super::kernels::FIXED_STATES;
    use super::*;
    use crate::mpc::arm_prediction::tests::two_joint_arm;

    const SETTINGS: RiccatiSettings = RiccatiSettings {
        max_iter: 40,
        tol: 1e-9,
        time_limit_s: None,
    };

    /// min 1/2 (x1^2 + u0^2) s.t. x1 - u0 = 1 and -u0 <= h; columns (x1, u0).
    fn toy(ineq_on_x1: bool) -> Result<RiccatiSolver, String> {
        let known = [
            Some(VarRole::State { stage: 1, index: 0 }),
            Some(VarRole::Input { stage: 0 }),
        ];
        let (colptr, rowval): (Vec<usize>, Vec<usize>) = if ineq_on_x1 {
            (vec![0, 2, 4], vec![0, 1, 0, 1])
        } else {
            (vec![0, 1, 3], vec![0, 0, 1])
        };
        let nzval = vec![1.0; rowval.len()];
        let a = CscView {
            n_rows: 2,
            n_cols: 2,
            colptr: &colptr,
            rowval: &rowval,
            nzval: &nzval,
        };
        let p = CscView {
            n_rows: 2,
            n_cols: 2,
            colptr: &[0, 1, 2],
            rowval: &[0, 1],
            nzval: &[1.0, 1.0],
        };
        RiccatiSolver::new(2, &known, &a, 1, &p, SETTINGS)
    }

    fn solve_toy(h: f64) -> [f64; 2] {
        let mut solver = toy(false).unwrap();
        // A values in CSC order: (0, x1) = 1, (0, u0) = -1, (1, u0) = -1.
        solver
            .load(&[1.0, -1.0, -1.0], &[0.0, 0.0], &[1.0, h])
            .unwrap();
        assert_eq!(solver.solve(), RiccatiStatus::Solved);
        let mut z = [0.0; 2];
        solver.write_solution(&mut z);
        z
    }

    #[test]
    fn toy_problem_known_answers() {
        // Inactive bound: u0 = -1/2, x1 = 1/2.
        let z = solve_toy(10.0);
        assert!(
            (z[0] - 0.5).abs() < 1e-7 && (z[1] + 0.5).abs() < 1e-7,
            "{z:?}"
        );
        // u0 >= 0 active: u0 = 0, x1 = 1.
        let z = solve_toy(0.0);
        assert!((z[0] - 1.0).abs() < 1e-7 && z[1].abs() < 1e-7, "{z:?}");
    }

    /// The MPC's Riccati solver loaded with a real QP: horizon `steps` x `dt_s`, the support
    /// constraint with `zmp`, case `i` of a crawl-like family (leg `i % 4` in swing from step
    /// `i % 3`, every fifth case none; a moving, tilted state and a payload).
    fn mpc_solver(
        steps: usize,
        dt_s: f64,
        zmp: crate::mpc::SupportMode,
        i: usize,
    ) -> RiccatiSolver {
        mpc_solver_with(steps, dt_s, zmp, i, None)
    }

    /// [`mpc_solver`], with the arm-aware prediction when given.
    fn mpc_solver_with(
        steps: usize,
        dt_s: f64,
        zmp: crate::mpc::SupportMode,
        i: usize,
        arm_prediction: Option<crate::mpc::ArmPrediction>,
    ) -> RiccatiSolver {
        use crate::mpc::{Mpc, MpcConfig, MpcInput, SrbdParams, SupportConfig};
        use nalgebra::{Matrix3, Vector3};
        let srbd = SrbdParams {
            mass_kg: 26.138,
            inertia_b_kgm2: Matrix3::from_diagonal(&Vector3::new(0.25, 1.5, 1.55)),
        };
        let config = MpcConfig {
            horizon_steps: steps,
            step_s: dt_s,
            support: SupportConfig::with_margin(zmp, Some(0.02)),
            tolerance: 1e-8,
            arm_prediction,
            ..MpcConfig::default()
        };
        let mut mpc = Mpc::new(srbd, config).unwrap();
        let (mut plan, mut feet) = (Vec::new(), Vec::new());
        for k in 0..steps {
            let mut c = [true; 4];
            if !i.is_multiple_of(5) && k >= i % 3 && k < steps - 1 {
                c[i % 4] = false;
            }
            plan.push(c);
            let mut f = [
                Vector3::new(0.2399, 0.134, 0.0),
                Vector3::new(0.2399, -0.134, 0.0),
                Vector3::new(-0.2399, 0.134, 0.0),
                Vector3::new(-0.2399, -0.134, 0.0),
            ];
            if !c[i % 4] {
                f[i % 4].x += 0.08;
            }
            feet.push(f);
        }
        let s = i as f64;
        let com = Vector3::new(0.01 * (0.7 * s).sin(), 0.005 * (1.3 * s).cos(), 0.34);
        let input = MpcInput {
            com_pos_w_m: com,
            com_vel_w_mps: Vector3::new(0.1 + 0.05 * (0.9 * s).sin(), 0.02 * s.cos(), 0.01),
            rpy_rad: Vector3::new(0.02 * s.sin(), -0.03 * (0.5 * s).cos(), 0.1 * s.sin()),
            angvel_w_radps: Vector3::new(0.1 * (2.0 * s).sin(), 0.05, -0.1 * s.cos()),
            com_vel_ref_w_mps: Vector3::new(0.1, 0.0, 0.0),
            yaw_rate_ref_radps: 0.0,
            com_height_ref_m: 0.35,
            rpy_ref_rad: Vector3::zeros(),
            contact_plan: &plan,
            foot_pos_w_m: &feet,
            hook_force_w_n: Vector3::new(0.0, 0.0, -10.0 * (i % 6) as f64),
            hook_pos_w_m: com + Vector3::new(0.55, 0.0, 0.05),
            ext_torque_w_nm: Vector3::zeros(),
            arm_q_rad: [0.0; 3],
            arm_dq_radps: [0.0; 3],
        };
        mpc.solve(&input).unwrap();
        mpc.riccati.clone()
    }

    /// The stage factorisation against a known answer: at the cold start's first Newton
    /// system of the MPC's QPs, each stage's P is the Schur complement of the states in
    /// `H + G' W G + F' P_{k+1} F`, formed in full and eliminated naively.
    #[test]
    fn factorisation_is_the_schur_complement_of_the_states() {
        use crate::mpc::SupportMode;
        for (steps, dt_s, zmp) in [
            (10, 0.05, SupportMode::Static),
            (12, 0.02, SupportMode::Static),
            (25, 0.02, SupportMode::Dynamic),
        ] {
            for i in 0..4 {
                let mut s = mpc_solver(steps, dt_s, zmp, i);
                s.initial_point().unwrap();
                s.residuals();
                s.factorise_newton().unwrap();
                let n = s.stages.len();
                for k in 0..n {
                    let st = &s.stages[k];
                    let (nu, nx, nv) = (st.nu, st.nx, st.nv());
                    let mut m = st.h.clone();
                    for &r in &st.live {
                        for a in 0..nv {
                            for b in 0..nv {
                                m[a * nv + b] += st.gm[r * nv + a] * st.wv[r] * st.gm[r * nv + b];
                            }
                        }
                    }
                    if k + 1 < n {
                        let pn = &s.stages[k + 1].p;
                        let nx1 = st.nx1;
                        for a in 0..nv {
                            for b in 0..nv {
                                let mut v = 0.0;
                                for q in 0..nx1 {
                                    for t in 0..nx1 {
                                        v += st.fc[a * nx1 + q]
                                            * pn[q * nx1 + t]
                                            * st.fc[b * nx1 + t];
                                    }
                                }
                                m[a * nv + b] += v;
                            }
                        }
                    }
                    // Gaussian elimination of the inputs.
                    for j in 0..nu {
                        let d = m[j * nv + j];
                        for a in j + 1..nv {
                            let f = m[a * nv + j] / d;
                            for b in j..nv {
                                m[a * nv + b] -= f * m[j * nv + b];
                            }
                        }
                    }
                    let scale = st.p.iter().fold(1.0f64, |x, v| x.max(v.abs()));
                    for a in 0..nx {
                        for b in 0..nx {
                            let (want, got) = (m[(nu + a) * nv + nu + b], st.p[a * nx + b]);
                            assert!(
                                (want - got).abs() <= 1e-10 * scale,
                                "{steps} {zmp:?} case {i} stage {k}: P {want} {got}"
                            );
                        }
                    }
                }
            }
        }
    }

    /// The fixed-size instance of the kernels runs the same operations as the run-time one:
    /// the factorisation, both vector passes and the re-simulation agree to the bit on the
    /// MPC's QPs.
    #[test]
    fn fixed_size_kernels_match_the_run_time_ones_bit_for_bit() {
        use crate::mpc::SupportMode;
        let dynamic = Kernels {
            states: None,
            avx2: false,
        };
        for (steps, dt_s, zmp, arm, states) in [
            (10, 0.05, SupportMode::Static, None, 12),
            (25, 0.02, SupportMode::Dynamic, None, 12),
            (12, 0.02, SupportMode::Static, Some(two_joint_arm()), 18),
        ] {
            for i in 0..4 {
                let mut s = mpc_solver_with(steps, dt_s, zmp, i, arm.clone());
                let best = s.kernels;
                assert_eq!(best.states, Some(states));
                s.initial_point().unwrap();
                s.residuals();
                for st in &mut s.stages {
                    for &r in &st.live {
                        st.wv[r] = st.lam[r] / st.s[r];
                    }
                    st.gh.copy_from_slice(&st.rd);
                }
                let mut reference = s.clone();
                reference.kernels = dynamic;
                reference.factorise().unwrap();
                reference.solve_vectors(true);
                reference.simulate();
                let plain = Kernels {
                    avx2: false,
                    ..best
                };
                for kernels in [plain, best] {
                    let mut t = s.clone();
                    t.kernels = kernels;
                    t.factorise().unwrap();
                    t.solve_vectors(true);
                    t.simulate();
                    let case = format!("{kernels:?}, {steps} x {dt_s}, case {i}");
                    for (k, (x, y)) in t.stages.iter().zip(&reference.stages).enumerate() {
                        assert_eq!(x.p, y.p, "P of stage {k}, {case}");
                        assert_eq!(x.l, y.l, "L of stage {k}, {case}");
                        assert_eq!(x.y, y.y, "Y of stage {k}, {case}");
                        assert_eq!(x.dz, y.dz, "dz of stage {k}, {case}");
                        assert_eq!(x.z, y.z, "z of stage {k}, {case}");
                        assert!(x.dz.iter().all(|v| v.is_finite()));
                    }
                }
            }
        }
    }

    /// The MPC's transitions (trapezoidal dynamics; the arm-aware MPC's identity `E`) take the
    /// sparse elimination, and it gives the dense elimination's answers.
    #[test]
    fn the_mpc_transitions_take_the_sparse_elimination() {
        use crate::mpc::SupportMode;
        for (steps, dt_s, zmp, arm) in [
            (10, 0.05, SupportMode::Static, None),
            (25, 0.02, SupportMode::Dynamic, None),
            (12, 0.02, SupportMode::Static, Some(two_joint_arm())),
        ] {
            for i in 0..4 {
                let s = mpc_solver_with(steps, dt_s, zmp, i, arm.clone());
                let n = s.stages.len();
                for (k, st) in s.stages.iter().enumerate().take(n - 1) {
                    assert!(st.transition.is_triangular(), "transition {k}");
                    let mut dense = st.clone();
                    transition::eliminate_dense(&mut dense).unwrap();
                    let case = format!("transition {k}, {steps} x {dt_s}, case {i}");
                    assert_eq!(st.fc, dense.fc, "F, {case}");
                    assert_eq!(st.c, dense.c, "c, {case}");
                    assert_eq!(st.fcol_start, dense.fcol_start, "{case}");
                    assert_eq!(st.fcol_row, dense.fcol_row, "{case}");
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&st.fcol_val), bits(&dense.fcol_val), "{case}");
                }
            }
        }
    }

    /// In-process timing of the factorisation and the vector passes, each instance of the
    /// kernels in turn, alternating, and of the transitions' elimination over their pattern
    /// and dense (a benchmark, not a check):
    /// `cargo test --release -p pacc-mpc --lib kernel_timing -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn kernel_timing() {
        use crate::mpc::SupportMode;
        let best = Kernels::for_states(&[FIXED_STATES[0]]);
        let mut instances = vec![
            Kernels {
                states: None,
                avx2: false,
            },
            Kernels {
                avx2: false,
                ..best
            },
        ];
        if best.avx2 {
            instances.push(best);
        }
        for (steps, dt_s, zmp) in [
            (10, 0.05, SupportMode::Static),
            (12, 0.02, SupportMode::Static),
            (25, 0.02, SupportMode::Dynamic),
        ] {
            let mut s = mpc_solver(steps, dt_s, zmp, 1);
            s.initial_point().unwrap();
            s.residuals();
            s.factorise_newton().unwrap();
            let (rounds, reps) = (400, 10);
            let mut times = vec![(Vec::new(), Vec::new()); instances.len()];
            for round in 0..rounds {
                // Each round in a different order of the instances.
                for n in 0..instances.len() {
                    let which = (n + round) % instances.len();
                    s.kernels = instances[which];
                    let t0 = Instant::now();
                    for _ in 0..reps {
                        s.factorise().unwrap();
                    }
                    let t1 = Instant::now();
                    for _ in 0..reps {
                        s.solve_vectors(true);
                    }
                    let t2 = Instant::now();
                    let us = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e6 / reps as f64;
                    times[which].0.push(us(t0, t1));
                    times[which].1.push(us(t1, t2));
                }
            }
            let median = |v: &mut Vec<f64>| {
                v.sort_by(f64::total_cmp);
                v[v.len() / 2]
            };
            for (kernels, (f, v)) in instances.iter().zip(&mut times) {
                println!(
                    "kernels={steps}x{dt_s} instance={kernels:?} factorise_us_median={:.2} \
                     solve_vectors_us_median={:.2}",
                    median(f),
                    median(v)
                );
            }
            // The transitions' elimination: over the pattern (as loaded) and dense.
            let mut elim = [Vec::new(), Vec::new()];
            for round in 0..rounds {
                for n in 0..2 {
                    let dense = (n + round) % 2 == 1;
                    let t0 = Instant::now();
                    for _ in 0..reps {
                        for st in &mut s.stages {
                            if dense {
                                transition::eliminate_dense(st).unwrap();
                            } else {
                                transition::eliminate(st).unwrap();
                            }
                        }
                    }
                    elim[dense as usize].push(t0.elapsed().as_secs_f64() * 1e6 / reps as f64);
                }
            }
            println!(
                "elimination={steps}x{dt_s} pattern_us_median={:.2} dense_us_median={:.2}",
                median(&mut elim[0]),
                median(&mut elim[1])
            );
        }
    }

    #[test]
    fn a_row_coupling_two_stages_is_rejected() {
        let err = toy(true).unwrap_err();
        assert!(err.contains("inequality row 1"), "{err}");
    }
}
