//! The kernels of the Riccati recursion: the backward factorisation of the Newton system
//! ([`factorise`]), the two vector passes ([`solve_vectors`]) and the re-simulation of the
//! states ([`simulate`]), written once over the state count as a type ([`Dim`]) and
//! instantiated for the MPC's state counts ([`Kernels`]).

use super::{above, Stage, PIVOT_FLOOR_REL};

/// Which instance of the kernels ([`factorise`], [`solve_vectors`], [`simulate`]) runs: all
/// run the same operations in the same order (no fused multiply-add), so they give the same
/// bits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Kernels {
    /// The state count of every stage after the first when it is one of [`FIXED_STATES`]
    /// (then fixed at compile time), `None`: run-time counts.
    pub(super) states: Option<usize>,
    /// Compiled for AVX2 (x86-64 processors that have it, detected at set-up).
    pub(super) avx2: bool,
}

/// The state counts with kernels compiled for them: the MPC's and the arm-aware MPC's.
pub(super) const FIXED_STATES: [usize; 2] =
    [super::super::model::NX, super::super::arm_prediction::NXA];

impl Kernels {
    /// The fastest instance for stages with `nx` states each (stage 0 excluded) on this
    /// processor.
    pub(super) fn for_states(nx: &[usize]) -> Self {
        let states = FIXED_STATES
            .into_iter()
            .find(|&n| nx.iter().all(|&m| m == n));
        #[cfg(target_arch = "x86_64")]
        let avx2 = states.is_some() && std::is_x86_feature_detected!("avx2");
        #[cfg(not(target_arch = "x86_64"))]
        let avx2 = false;
        Self { states, avx2 }
    }

    /// [`factorise`] with this instance.
    pub(super) fn factorise(self, stages: &mut [Stage]) -> Result<(), ()> {
        self.run(stages, Factorise)
    }

    /// [`solve_vectors`] with this instance.
    pub(super) fn solve_vectors(self, stages: &mut [Stage], affine: bool) {
        self.run(stages, SolveVectors(affine))
    }

    /// [`simulate`] with this instance.
    pub(super) fn simulate(self, stages: &mut [Stage]) {
        self.run(stages, Simulate)
    }

    /// Runs `kernel` with this instance.
    fn run<K: Kernel>(self, stages: &mut [Stage], kernel: K) -> K::Output {
        const A: usize = FIXED_STATES[0];
        const B: usize = FIXED_STATES[1];
        match (self.states, self.avx2) {
            (Some(A), false) => kernel.run(stages, Fixed::<A>),
            (Some(B), false) => kernel.run(stages, Fixed::<B>),
            // SAFETY: `avx2` is set only where the processor has AVX2.
            #[cfg(target_arch = "x86_64")]
            (Some(A), true) => unsafe { avx2::run::<K, A>(stages, kernel) },
            #[cfg(target_arch = "x86_64")]
            (Some(B), true) => unsafe { avx2::run::<K, B>(stages, kernel) },
            _ => kernel.run(stages, Dynamic),
        }
    }
}

/// A computation over the stages written once for every [`Dim`].
trait Kernel {
    type Output;
    fn run<D: Dim>(self, stages: &mut [Stage], dim: D) -> Self::Output;
}

/// [`factorise`].
struct Factorise;

impl Kernel for Factorise {
    type Output = Result<(), ()>;
    #[inline(always)]
    fn run<D: Dim>(self, stages: &mut [Stage], dim: D) -> Result<(), ()> {
        factorise(stages, dim)
    }
}

/// [`solve_vectors`] (`.0`: the affine dynamics).
struct SolveVectors(bool);

impl Kernel for SolveVectors {
    type Output = ();
    #[inline(always)]
    fn run<D: Dim>(self, stages: &mut [Stage], dim: D) {
        solve_vectors(stages, self.0, dim)
    }
}

/// [`simulate`].
struct Simulate;

impl Kernel for Simulate {
    type Output = ();
    #[inline(always)]
    fn run<D: Dim>(self, stages: &mut [Stage], dim: D) {
        simulate(stages, dim)
    }
}

/// The number of states of a stage as the kernels of [`factorise`] and [`solve_vectors`] see
/// it: fixed at compile time when every stage after the first has the same `N` states (one
/// of [`FIXED_STATES`]), so that their loops over states unroll and their sums over inputs
/// stay in registers ([`Dim::Vector`]); read from the stage otherwise. Both instances run the
/// same operations in the same order (bit-identical results).
trait Dim: Copy {
    /// A vector of states on the stack.
    type Vector: AsRef<[f64]> + AsMut<[f64]>;
    /// The state count of a stage holding `n > 0` states (for [`Fixed`] the constant `N`).
    fn nonzero(self, n: usize) -> usize;
    /// A vector of `n = self.nonzero(..)` states, copied from `v`.
    fn vector(self, v: &[f64]) -> Self::Vector;
    /// A vector of `n = self.nonzero(..)` zeros.
    #[inline(always)]
    fn zeros(self, n: usize) -> Self::Vector {
        self.vector(&[0.0; MAX_STATES][..n])
    }
}

/// `N` states in every stage but the first (which has none).
#[derive(Debug, Clone, Copy)]
struct Fixed<const N: usize>;

impl<const N: usize> Dim for Fixed<N> {
    type Vector = [f64; N];
    #[inline(always)]
    fn nonzero(self, n: usize) -> usize {
        debug_assert_eq!(n, N);
        N
    }
    #[inline(always)]
    fn vector(self, v: &[f64]) -> [f64; N] {
        let mut out = [0.0; N];
        out.copy_from_slice(v);
        out
    }
}

/// Any number of states per stage, up to [`MAX_STATES`].
#[derive(Debug, Clone, Copy)]
struct Dynamic;

/// The most states a stage may have.
pub(super) const MAX_STATES: usize = 64;

/// A vector of up to [`MAX_STATES`] states on the stack.
#[derive(Debug, Clone, Copy)]
struct StackVector {
    v: [f64; MAX_STATES],
    n: usize,
}

impl AsRef<[f64]> for StackVector {
    fn as_ref(&self) -> &[f64] {
        &self.v[..self.n]
    }
}

impl AsMut<[f64]> for StackVector {
    fn as_mut(&mut self) -> &mut [f64] {
        &mut self.v[..self.n]
    }
}

impl Dim for Dynamic {
    type Vector = StackVector;
    #[inline(always)]
    fn nonzero(self, n: usize) -> usize {
        n
    }
    #[inline(always)]
    fn vector(self, v: &[f64]) -> StackVector {
        let mut out = StackVector {
            v: [0.0; MAX_STATES],
            n: v.len(),
        };
        out.v[..v.len()].copy_from_slice(v);
        out
    }
}

/// `acc += a x` over the length of `acc` (a compile-time constant for [`Fixed`], so that the
/// loop unrolls and `acc` stays in registers).
#[inline(always)]
fn add_scaled(acc: &mut [f64], a: f64, x: &[f64]) {
    let x = &x[..acc.len()];
    for (v, xi) in acc.iter_mut().zip(x) {
        *v += a * xi;
    }
}

/// Backward Riccati recursion of the matrices: per stage `H + G' W G + F' P_{k+1} F` (W in
/// `wv`), the Cholesky factor L of its input block, `Y = L^-1 H_ux` and `P_k = H_xx - Y'Y`.
#[inline(always)]
fn factorise<D: Dim>(stages: &mut [Stage], dim: D) -> Result<(), ()> {
    let n = stages.len();
    for k in (0..n).rev() {
        let (head, tail) = stages.split_at_mut(k + 1);
        let st = &mut head[k];
        let (nu, nx, nx1) = (st.nu, st.nx, st.nx1);
        let nv = nu + nx;
        let Stage {
            h,
            gm,
            vnz,
            vnz_start,
            live,
            wv,
            hw,
            pf,
            fcol_start,
            fcol_row,
            fcol_val,
            l,
            y,
            p,
            act,
            ..
        } = st;
        hw.copy_from_slice(h);
        for &i in live.iter() {
            let w = wv[i];
            let nz = &vnz[vnz_start[i]..vnz_start[i + 1]];
            let row = &gm[i * nv..(i + 1) * nv];
            for &a in nz {
                let ga = row[a] * w;
                let hrow = &mut hw[a * nv..(a + 1) * nv];
                for &b in nz {
                    hrow[b] += ga * row[b];
                }
            }
        }
        if k + 1 < n {
            let nx1 = dim.nonzero(nx1);
            let pn = &tail[0].p[..];
            // PF = P_{k+1} F (row-major nx1 x nv); column j is a combination of the columns
            // (= rows, P symmetric) of P. Then F'PF by rows: row a is a combination of rows
            // of PF, full (symmetric by construction).
            for j in 0..nv {
                let mut col = dim.zeros(nx1);
                for e in fcol_start[j]..fcol_start[j + 1] {
                    let (r, v) = (fcol_row[e], fcol_val[e]);
                    add_scaled(col.as_mut(), v, &pn[r * nx1..(r + 1) * nx1]);
                }
                for (row, &c) in pf.chunks_exact_mut(nv).zip(col.as_ref()) {
                    row[j] = c;
                }
            }
            for a in 0..nv {
                let hrow = &mut hw[a * nv..(a + 1) * nv];
                for e in fcol_start[a]..fcol_start[a + 1] {
                    let (r, v) = (fcol_row[e], fcol_val[e]);
                    for (hv, pv) in hrow.iter_mut().zip(&pf[r * nv..(r + 1) * nv]) {
                        *hv += v * pv;
                    }
                }
            }
        }
        // Cholesky factor of the coupled inputs' block (l row-major with stride nu, lower,
        // in the order of `act`); the others' pivots are their diagonal entries.
        let na = act.len();
        for j in 0..nu {
            if !above(hw[j * nv + j], 0.0) || !hw[j * nv + j].is_finite() {
                return Err(());
            }
        }
        for jj in 0..na {
            let j = act[jj];
            let mut d = hw[j * nv + j];
            for v in &l[jj * nu..jj * nu + jj] {
                d -= v * v;
            }
            // Late iterations weigh active rows by up to ~1e12: rounding can then turn a tiny
            // positive pivot non-positive. A pivot floor relative to the diagonal keeps the
            // Newton direction finite; the residuals are exact, so accuracy is unaffected.
            let floor = PIVOT_FLOOR_REL * hw[j * nv + j];
            if !d.is_finite() || !above(floor, 0.0) {
                return Err(());
            }
            let djj = d.max(floor).sqrt();
            l[jj * nu + jj] = djj;
            for (ii, &i) in act.iter().enumerate().take(na).skip(jj + 1) {
                let (top, bottom) = l.split_at_mut(ii * nu);
                let lj = &top[jj * nu..jj * nu + jj];
                let li = &mut bottom[..nu];
                let dot: f64 = li[..jj].iter().zip(lj).map(|(a, b)| a * b).sum();
                li[jj] = (hw[i * nv + j] - dot) / djj;
            }
        }
        if nx == 0 {
            continue;
        }
        let nx = dim.nonzero(nx);
        // Y = L^-1 H_ux (row-major na x nx), by rows, each summed on the stack.
        for ii in 0..na {
            let i = act[ii];
            let (done, rest) = y.split_at_mut(ii * nx);
            let mut yi = dim.vector(&hw[i * nv + nu..(i + 1) * nv]);
            for q in 0..ii {
                add_scaled(yi.as_mut(), -l[ii * nu + q], &done[q * nx..(q + 1) * nx]);
            }
            let inv = 1.0 / l[ii * nu + ii];
            for (out, v) in rest[..nx].iter_mut().zip(yi.as_ref()) {
                *out = v * inv;
            }
        }
        // P_k = H_xx - Y'Y, by rows, each summed on the stack.
        for a in 0..nx {
            let mut pa = dim.vector(&hw[(nu + a) * nv + nu..(nu + a + 1) * nv]);
            for ii in 0..na {
                let yi = &y[ii * nx..(ii + 1) * nx];
                add_scaled(pa.as_mut(), -yi[a], yi);
            }
            p[a * nx..(a + 1) * nx].copy_from_slice(pa.as_ref());
        }
    }
    Ok(())
}

/// Backward and forward vector passes: the step dz of the Newton QP with gradient `gh` at
/// dz = 0 and the dynamics `dx_{k+1} = F dz_k (+ c_k if `affine`)`.
#[inline(always)]
fn solve_vectors<D: Dim>(stages: &mut [Stage], affine: bool, d: D) {
    let n = stages.len();
    for k in (0..n).rev() {
        let (head, tail) = stages.split_at_mut(k + 1);
        let st = &mut head[k];
        let (nu, nx, nx1) = (st.nu, st.nx, st.nx1);
        let Stage {
            gh,
            c,
            fcol_start,
            fcol_row,
            fcol_val,
            l,
            y,
            lv,
            pv,
            act,
            ..
        } = st;
        if k + 1 < n {
            let nx1 = d.nonzero(nx1);
            let next = &tail[0];
            // t = p_{k+1} + P_{k+1} c (c only for the affine dynamics).
            let mut t = d.vector(&next.pv);
            if affine {
                for (r, &cr) in c.iter().enumerate() {
                    add_scaled(t.as_mut(), cr, &next.p[r * nx1..(r + 1) * nx1]);
                }
            }
            let t = t.as_ref();
            for (j, g) in gh.iter_mut().enumerate() {
                let (s0, s1) = (fcol_start[j], fcol_start[j + 1]);
                let v: f64 = fcol_row[s0..s1]
                    .iter()
                    .zip(&fcol_val[s0..s1])
                    .map(|(&r, fv)| fv * t[r])
                    .sum();
                *g += v;
            }
        }
        let na = act.len();
        for ii in 0..na {
            let dot: f64 = l[ii * nu..ii * nu + ii]
                .iter()
                .zip(&lv[..ii])
                .map(|(a, b)| a * b)
                .sum();
            lv[ii] = (gh[act[ii]] - dot) / l[ii * nu + ii];
        }
        if nx > 0 {
            let nx = d.nonzero(nx);
            let mut p = d.vector(&gh[nu..nu + nx]);
            for ii in 0..na {
                add_scaled(p.as_mut(), -lv[ii], &y[ii * nx..(ii + 1) * nx]);
            }
            pv.copy_from_slice(p.as_ref());
        }
    }
    for k in 0..n {
        let (head, tail) = stages.split_at_mut(k + 1);
        let st = &mut head[k];
        let (nu, nx) = (st.nu, st.nx);
        let nv = nu + nx;
        let Stage {
            dz,
            tmp,
            l,
            y,
            lv,
            c,
            gh,
            hw,
            act,
            fcol_start,
            fc,
            ..
        } = st;
        // du = -L^-T (l + Y dx) for the coupled inputs (dx was set by the previous stage),
        // -gh / H for the others.
        let (du, dx) = dz.split_at_mut(nu);
        for j in 0..nu {
            du[j] = -gh[j] / hw[j * nv + j];
        }
        let na = act.len();
        if nx > 0 {
            let nx = d.nonzero(nx);
            let dx = &dx[..nx];
            for ii in 0..na {
                let yx: f64 = y[ii * nx..(ii + 1) * nx]
                    .iter()
                    .zip(dx)
                    .map(|(a, b)| a * b)
                    .sum();
                tmp[ii] = lv[ii] + yx;
            }
        } else {
            tmp[..na].copy_from_slice(&lv[..na]);
        }
        for ii in (0..na).rev() {
            let mut v = tmp[ii];
            for q in ii + 1..na {
                v -= l[q * nu + ii] * tmp[q];
            }
            tmp[ii] = v / l[ii * nu + ii];
        }
        for ii in 0..na {
            du[act[ii]] = -tmp[ii];
        }
        if k + 1 < n {
            let next = &mut tail[0];
            let nxt = &mut next.dz[next.nu..];
            let nx1 = d.nonzero(nxt.len());
            let mut x1 = if affine { d.vector(c) } else { d.zeros(nx1) };
            for (j, &dzj) in dz.iter().enumerate() {
                if dzj != 0.0 && fcol_start[j + 1] > fcol_start[j] {
                    add_scaled(x1.as_mut(), dzj, &fc[j * nx1..(j + 1) * nx1]);
                }
            }
            nxt.copy_from_slice(x1.as_ref());
        }
    }
}

/// The states from the inputs: `x_{k+1} = F_k z_k + c_k`, stage by stage (summed over the
/// columns of F, each row in the order of the columns).
#[inline(always)]
fn simulate<D: Dim>(stages: &mut [Stage], d: D) {
    for k in 0..stages.len() - 1 {
        let (head, tail) = stages.split_at_mut(k + 1);
        let st = &head[k];
        let next = &mut tail[0];
        let nx1 = d.nonzero(st.nx1);
        let mut x1 = d.vector(&st.c);
        for (j, &zj) in st.z.iter().enumerate() {
            if st.fcol_start[j + 1] > st.fcol_start[j] {
                add_scaled(x1.as_mut(), zj, &st.fc[j * nx1..(j + 1) * nx1]);
            }
        }
        next.z[next.nu..].copy_from_slice(x1.as_ref());
    }
}

/// The fixed-size kernels compiled for AVX2 (the generic ones inlined into a function with
/// the feature enabled).
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Fixed, Kernel, Stage};

    /// `kernel` with `N` states per stage.
    ///
    /// # Safety
    /// The processor must have AVX2.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn run<K: Kernel, const N: usize>(
        stages: &mut [Stage],
        kernel: K,
    ) -> K::Output {
        kernel.run(stages, Fixed::<N>)
    }
}
