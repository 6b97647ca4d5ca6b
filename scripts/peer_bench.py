#!/usr/bin/env python3
"""Solves the MPC's recorded QPs with public QP solvers and compares them with ours.

Reads the dump of `solve_stats --dump DIR` (format `pacc-mpc-qp/1`, described in
docs/benchmarks.md, "Against the public solvers"): DIR/<steps>x<dt>/qps.jsonl, one JSON object
a line with

    n, m, n_eq, n_ineq        variables, rows (n_eq equality rows first, then n_ineq rows)
    P {colptr,rowval,nzval}   cost matrix, upper triangle, CSC (0-based)
    q                         linear cost
    A {colptr,rowval,nzval}   constraint matrix, CSC (0-based)
    b                         right-hand side: A z + s = b, s in {0}^n_eq x R+^n_ineq
    ours, clarabel_rs         the Riccati backend's and in-process Clarabel's answer: status,
                              iterations, objective (1/2 z'Pz + q'z), max_violation,
                              solver_us_median (time in the QP backend, median over the repeats
                              of the Rust run), solve_us_median (all of Mpc::solve)

Each QP is solved cold by every peer, `--repeats` times with a fresh set-up each time; the
timer (time.perf_counter_ns) brackets only the solve call where the API separates set-up and
solve (all peers here do), and the solver's own reported solve time is recorded as well. The
per-QP median over the repeats gives, per horizon and solver, the median and 99th percentile
over the QPs. One line per horizon and solver, ours first:

    peer=NAME horizon=H solve_us_median=X solve_us_p99=Y iterations_median=Z ratio_to_ours=R agree=K/N

`ratio_to_ours` is the peer's median over ours (the Riccati backend's `solver_us_median`).
A QP agrees when the peer reports success, its objective (computed here from its x) is within
`--obj-rtol` of ours relative to max(1, |ours|), and its x violates no constraint by more than
`--viol-tol`. A second line per peer (`detail peer=...`) gives the solver-reported median time,
the median time of the (untimed above) set-up call, failures, the largest objective difference
and the largest violation. Ours (`solver_us_median`) includes loading q, A and b into the
backend each solve; a peer's set-up (scaling, symbolic factorisation) is not in its time.

Exit status: 0 on success, 2 on a missing or malformed dump (the message names the file and
line), 1 if a requested solver package is missing.
"""

import argparse
import json
import math
import os
import sys
import time

HORIZONS = ("10x0.05", "12x0.02", "25x0.02")
FORMAT = "pacc-mpc-qp/1"
TOL = 1e-5


class DumpError(Exception):
    """A missing or malformed dump; the message names the file (and line)."""


def fail(msg, code):
    print(f"peer_bench: error: {msg}", file=sys.stderr)
    sys.exit(code)


try:
    import numpy as np
    import scipy.sparse as sp
except ImportError as e:  # pragma: no cover
    fail(f"{e}; run scripts/peer-bench.sh (it installs numpy, scipy and the solvers)", 1)


# ----------------------------------------------------------------------------- loading


def _csc(obj, key, n_rows, n_cols, where):
    m = obj.get(key)
    if not isinstance(m, dict) or not all(k in m for k in ("colptr", "rowval", "nzval")):
        raise DumpError(f"{where}: '{key}' must be an object with colptr, rowval, nzval")
    colptr = np.asarray(m["colptr"], dtype=np.int64)
    rowval = np.asarray(m["rowval"], dtype=np.int64)
    nzval = np.asarray(m["nzval"], dtype=np.float64)
    if colptr.ndim != 1 or len(colptr) != n_cols + 1:
        raise DumpError(f"{where}: {key}.colptr has {len(colptr)} entries, expected {n_cols + 1}")
    if colptr[0] != 0 or np.any(np.diff(colptr) < 0) or colptr[-1] != len(rowval):
        raise DumpError(f"{where}: {key}.colptr is not a valid CSC column pointer array")
    if len(nzval) != len(rowval):
        raise DumpError(f"{where}: {key} has {len(rowval)} row indices and {len(nzval)} values")
    if len(rowval) and (rowval.min() < 0 or rowval.max() >= n_rows):
        raise DumpError(f"{where}: {key}.rowval out of range 0..{n_rows}")
    if not np.all(np.isfinite(nzval)):
        raise DumpError(f"{where}: {key}.nzval has non-finite values")
    return sp.csc_matrix((nzval, rowval, colptr), shape=(n_rows, n_cols))


def _vec(obj, key, length, where):
    v = obj.get(key)
    if not isinstance(v, list):
        raise DumpError(f"{where}: '{key}' must be an array")
    a = np.asarray(v, dtype=np.float64)
    if a.shape != (length,):
        raise DumpError(f"{where}: '{key}' has {a.size} entries, expected {length}")
    if not np.all(np.isfinite(a)):
        raise DumpError(f"{where}: '{key}' has non-finite values")
    return a


class Qp:
    """One dumped QP (Clarabel's form) with the views the peers need."""

    def __init__(self, obj, where):
        if not isinstance(obj, dict):
            raise DumpError(f"{where}: not a JSON object")
        if obj.get("format") != FORMAT:
            raise DumpError(f"{where}: format {obj.get('format')!r}, expected {FORMAT!r}")
        try:
            n, m, n_eq, n_ineq = (int(obj[k]) for k in ("n", "m", "n_eq", "n_ineq"))
            self.horizon = str(obj["horizon"])
            self.horizon_steps = int(obj["horizon_steps"])
            self.index = int(obj["index"])
            ours, clar = obj["ours"], obj["clarabel_rs"]
            for r in (ours, clar):
                r["iterations"] = int(r["iterations"])
                r["status"] = str(r["status"])
                for k in ("objective", "solver_us_median", "max_violation"):
                    r[k] = float(r[k])
                    if not math.isfinite(r[k]):
                        raise ValueError(f"non-finite {k}")
        except (KeyError, TypeError, ValueError) as e:
            raise DumpError(f"{where}: missing or invalid field: {e}") from None
        if n_eq + n_ineq != m or min(n, m, n_eq, n_ineq) < 0:
            raise DumpError(f"{where}: n_eq + n_ineq = {n_eq + n_ineq} != m = {m}")
        self.n, self.m, self.n_eq, self.n_ineq = n, m, n_eq, n_ineq
        self.P_upper = _csc(obj, "P", n, n, where)
        if sp.tril(self.P_upper, k=-1).nnz:
            raise DumpError(f"{where}: P has entries below the diagonal (upper triangle expected)")
        self.P_full = (self.P_upper + sp.triu(self.P_upper, k=1).T).tocsc()
        self.q = _vec(obj, "q", n, where)
        self.A = _csc(obj, "A", m, n, where)
        self.b = _vec(obj, "b", m, where)
        self.A_eq = self.A[:n_eq, :].tocsc()
        self.b_eq = self.b[:n_eq]
        self.A_in = self.A[n_eq:, :].tocsc()
        self.b_in = self.b[n_eq:]
        self.ours = ours
        self.clarabel_rs = clar
        self._cache = {}

    def cached(self, key, make):
        """Data derived for one peer (dense copies, reordered matrices), made once per QP so
        that the timed set-up is the solver's own."""
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]

    def objective(self, x):
        return 0.5 * float(x @ (self.P_full @ x)) + float(self.q @ x)

    def max_violation(self, x):
        r_eq = self.A_eq @ x - self.b_eq
        r_in = self.A_in @ x - self.b_in
        v = 0.0
        if r_eq.size:
            v = max(v, float(np.max(np.abs(r_eq))))
        if r_in.size:
            v = max(v, float(np.max(r_in)))
        return v

    def stagewise_permutation(self):
        """New-to-old column order grouping the variables by stage: (u_0), (x_k, s_k, u_k)
        for k = 1..N-1, (x_N, s_N); the layout of the columns is documented on
        pacc_mpc::mpc::QpData (states, then forces, then one slack per state if any)."""
        N, nx, nu = self.horizon_steps, 12, 12
        slacks = self.n - N * (nx + nu)
        if slacks not in (0, N):
            raise DumpError(f"QP {self.horizon}#{self.index}: {self.n} columns do not match "
                            f"the documented layout for N = {N}")
        perm = []
        for k in range(N + 1):
            if k >= 1:
                perm += range((k - 1) * nx, k * nx)
                if slacks:
                    perm.append(N * (nx + nu) + k - 1)
            if k < N:
                perm += range(N * nx + k * nu, N * nx + (k + 1) * nu)
        return np.asarray(perm)


def load_dump(root):
    if not os.path.isdir(root):
        raise DumpError(f"{root}: no such directory (run solve_stats --dump {root} first)")
    dump = {}
    for h in HORIZONS:
        path = os.path.join(root, h, "qps.jsonl")
        if not os.path.isfile(path):
            raise DumpError(f"{path}: missing (expected one file per horizon: "
                            f"{', '.join(HORIZONS)})")
        qps = []
        with open(path, encoding="utf-8") as f:
            for lineno, line in enumerate(f, 1):
                if not line.strip():
                    continue
                where = f"{path}:{lineno}"
                try:
                    obj = json.loads(line)
                except json.JSONDecodeError as e:
                    raise DumpError(f"{where}: not valid JSON ({e})") from None
                qp = Qp(obj, where)
                if qp.horizon != h:
                    raise DumpError(f"{where}: horizon {qp.horizon!r} in the folder of {h!r}")
                qps.append(qp)
        if not qps:
            raise DumpError(f"{path}: no QP in the file")
        dump[h] = qps
    return dump


# ----------------------------------------------------------------------------- peers
#
# Each peer: setup(qp) -> state (not timed), solve(state) -> None (timed), and
# result(state, qp) -> (ok, x, iterations, reported_solve_us or nan).


class Clarabel:
    name = "clarabel"
    settings_doc = ("tol_gap_abs = tol_gap_rel = tol_feas = 1e-5, presolve off, "
                    "iterative refinement off, equilibration on (the MPC's Rust settings); "
                    "timed: solve() (the constructor does the set-up)")

    def __init__(self):
        import clarabel
        self.mod = clarabel
        self.version = clarabel.__version__

    def setup(self, qp):
        c = self.mod
        s = c.DefaultSettings()
        s.verbose = False
        s.presolve_enable = False
        s.input_sparse_dropzeros = False
        s.tol_gap_abs = s.tol_gap_rel = s.tol_feas = TOL
        s.equilibrate_enable = True
        s.iterative_refinement_enable = False
        cones = [c.ZeroConeT(qp.n_eq), c.NonnegativeConeT(qp.n_ineq)]
        return {"solver": c.DefaultSolver(qp.P_upper, qp.q, qp.A, qp.b, cones, s)}

    def solve(self, st):
        st["sol"] = st["solver"].solve()

    def result(self, st, qp):
        sol = st["sol"]
        ok = str(sol.status) in ("Solved", "AlmostSolved")
        return ok, np.asarray(sol.x), sol.iterations, sol.solve_time * 1e6


class Osqp:
    name = "osqp"

    def __init__(self, polishing=False):
        import osqp
        self.mod = osqp
        self.version = osqp.__version__
        self.polishing = polishing
        if polishing:
            self.name = "osqp_polish"
        self.settings_doc = (f"eps_abs = eps_rel = 1e-5, polishing "
                             f"{'on' if polishing else 'off'}, otherwise defaults (max_iter "
                             f"4000, adaptive rho); l = -inf for the inequality rows, l = u = b "
                             f"for the equalities; timed: solve() (setup() factorises)")

    def setup(self, qp):
        l = np.concatenate([qp.b_eq, np.full(qp.n_ineq, -np.inf)])
        o = self.mod.OSQP()
        o.setup(qp.P_upper, qp.q, qp.A, l, qp.b, eps_abs=TOL, eps_rel=TOL, verbose=False,
                polishing=self.polishing)
        return {"solver": o}

    def solve(self, st):
        st["res"] = st["solver"].solve(raise_error=False)

    def result(self, st, qp):
        res = st["res"]
        ok = res.info.status_val == self.mod.constant("OSQP_SOLVED")
        x = np.asarray(res.x) if res.x is not None else np.full(qp.n, np.nan)
        return ok, x, res.info.iter, res.info.solve_time * 1e6


class Piqp:
    def __init__(self, kind="sparse"):
        import piqp
        self.mod = piqp
        self.version = piqp.__version__
        self.kind = kind
        self.name = {"sparse": "piqp", "multistage": "piqp_multistage",
                     "dense": "piqp_dense"}[kind]
        extra = {
            "sparse": "SparseSolver, kkt_solver sparse_ldlt (default)",
            "multistage": "SparseSolver, kkt_solver sparse_multistage, variables reordered "
                          "stage-wise (u_0 | x_k s_k u_k | x_N s_N)",
            "dense": "DenseSolver (dense P, A, G)",
        }[kind]
        self.settings_doc = (f"{extra}; eps_abs = eps_rel = eps_duality_gap_abs = "
                             f"eps_duality_gap_rel = 1e-5, otherwise defaults; A z = b_eq, "
                             f"G z <= h_u (no h_l); timed: solve() (setup() does the set-up)")

    def setup(self, qp):
        p = self.mod
        if self.kind == "dense":
            s = p.DenseSolver()
        else:
            s = p.SparseSolver()
        st = s.settings
        st.verbose = False
        st.compute_timings = True
        st.eps_abs = st.eps_rel = TOL
        st.eps_duality_gap_abs = st.eps_duality_gap_rel = TOL
        perm = None
        if self.kind == "multistage":
            st.kkt_solver = p.KKTSolver.sparse_multistage

            def reorder():
                perm = qp.stagewise_permutation()
                return (perm, sp.triu(qp.P_full[perm, :][:, perm], format="csc"), qp.q[perm],
                        qp.A_eq[:, perm].tocsc(), qp.A_in[:, perm].tocsc())

            perm, P, q, A, G = qp.cached("stagewise", reorder)
        elif self.kind == "dense":
            P, q, A, G = qp.cached("dense", lambda: (qp.P_upper.toarray(), qp.q,
                                                      qp.A_eq.toarray(), qp.A_in.toarray()))
        else:
            P, q, A, G = qp.P_upper, qp.q, qp.A_eq, qp.A_in
        s.setup(P, q, A, qp.b_eq, G, None, qp.b_in)
        return {"solver": s, "perm": perm}

    def solve(self, st):
        st["status"] = st["solver"].solve()

    def result(self, st, qp):
        s = st["solver"]
        ok = st["status"] == self.mod.PIQP_SOLVED
        x = np.asarray(s.result.x)
        if st["perm"] is not None:
            x_old = np.empty_like(x)
            x_old[st["perm"]] = x
            x = x_old
        return ok, x, s.result.info.iter, s.result.info.solve_time * 1e6


class PiqpUpdate(Piqp):
    """PIQP as an MPC would use it: one solver per horizon, set up once on the horizon's
    first QP; each solve is timed as update(c, A, b, G, h_u) + solve() (the pattern is the
    same for every QP of a horizon), like ours, which loads q, A and b every solve."""

    def __init__(self):
        super().__init__("sparse")
        self.name = "piqp_update"
        self.settings_doc = ("SparseSolver as piqp, set up once per horizon (first QP); "
                             "timed: update(c, A, b, G, h_u) + solve() (update redoes the "
                             "scaling: preconditioner_reuse_on_update off, the default)")
        self.solvers = {}

    def setup(self, qp):
        if qp.horizon not in self.solvers:
            self.solvers[qp.horizon] = super().setup(qp)["solver"]
        return {"solver": self.solvers[qp.horizon], "perm": None, "qp": qp}

    def solve(self, st):
        qp = st["qp"]
        st["solver"].update(c=qp.q, A=qp.A_eq, b=qp.b_eq, G=qp.A_in, h_u=qp.b_in)
        st["status"] = st["solver"].solve()


class ProxQp:
    def __init__(self, kind="sparse"):
        import proxsuite
        self.mod = proxsuite.proxqp
        self.version = proxsuite.__version__
        self.kind = kind
        self.name = "proxqp" if kind == "sparse" else "proxqp_dense"
        self.settings_doc = (f"proxqp.{kind}.QP; eps_abs = eps_rel = 1e-5, duality-gap check "
                             f"on with eps_duality_gap_abs = eps_duality_gap_rel = 1e-5, "
                             f"initial guess EQUALITY_CONSTRAINED_INITIAL_GUESS (default, cold), "
                             f"otherwise defaults; C z in [-1e20, b_in]; timed: solve() "
                             f"(init() does the set-up and the preconditioner)")

    def setup(self, qp):
        mod = self.mod.sparse if self.kind == "sparse" else self.mod.dense
        s = mod.QP(qp.n, qp.n_eq, qp.n_ineq)
        st = s.settings
        st.verbose = False
        st.compute_timings = True
        st.eps_abs = st.eps_rel = TOL
        st.check_duality_gap = True
        st.eps_duality_gap_abs = st.eps_duality_gap_rel = TOL
        lo = np.full(qp.n_ineq, -1e20)
        if self.kind == "sparse":
            s.init(qp.P_full, qp.q, qp.A_eq, qp.b_eq, qp.A_in, lo, qp.b_in)
        else:
            H, A, C = qp.cached("dense_full", lambda: (qp.P_full.toarray(), qp.A_eq.toarray(),
                                                       qp.A_in.toarray()))
            s.init(H, qp.q, A, qp.b_eq, C, lo, qp.b_in)
        return {"solver": s}

    def solve(self, st):
        st["solver"].solve()

    def result(self, st, qp):
        r = st["solver"].results
        ok = r.info.status == self.mod.PROXQP_SOLVED
        return ok, np.asarray(r.x), r.info.iter, r.info.solve_time  # proxsuite reports us


PEERS = {
    "clarabel": lambda: Clarabel(),
    "osqp": lambda: Osqp(),
    "osqp_polish": lambda: Osqp(polishing=True),
    "piqp": lambda: Piqp("sparse"),
    "piqp_update": lambda: PiqpUpdate(),
    "piqp_multistage": lambda: Piqp("multistage"),
    "piqp_dense": lambda: Piqp("dense"),
    "proxqp": lambda: ProxQp("sparse"),
    "proxqp_dense": lambda: ProxQp("dense"),
}
# osqp_polish is left out by default: polishing runs only after a converged solve, and OSQP
# rarely converges on these QPs within its 4000 iterations (docs/benchmarks.md).
DEFAULT_PEERS = ",".join(p for p in PEERS if p != "osqp_polish")


# ----------------------------------------------------------------------------- benchmark


def pct(values, p):
    """The same rank rule as solve_stats: sorted[round((len - 1) p)]."""
    v = sorted(values)
    return v[int(round((len(v) - 1) * p))]


def median_int(values):
    v = sorted(values)
    return v[len(v) // 2]


def bench_peer(peer, qps, repeats, obj_rtol, viol_tol):
    times, reported, iters, setups = [], [], [], []
    agree, obj_diff_max, viol_max, failed = 0, 0.0, 0.0, 0
    for qp in qps:
        t_qp, rep_qp, setup_qp = [], [], []
        for _ in range(repeats):
            ts = time.perf_counter_ns()
            st = peer.setup(qp)
            t0 = time.perf_counter_ns()
            setup_qp.append((t0 - ts) / 1e3)
            peer.solve(st)
            t1 = time.perf_counter_ns()
            t_qp.append((t1 - t0) / 1e3)
            ok, x, it, rep_us = peer.result(st, qp)
            rep_qp.append(rep_us)
        times.append(pct(t_qp, 0.5))
        setups.append(pct(setup_qp, 0.5))
        reported.append(pct(rep_qp, 0.5))
        iters.append(int(it))
        ours = float(qp.ours["objective"])
        if ok and np.all(np.isfinite(x)):
            d = abs(qp.objective(x) - ours) / max(1.0, abs(ours))
            v = qp.max_violation(x)
            obj_diff_max = max(obj_diff_max, d)
            viol_max = max(viol_max, v)
            if d <= obj_rtol and v <= viol_tol:
                agree += 1
        else:
            failed += 1
    return {
        "median": pct(times, 0.5), "p99": pct(times, 0.99), "iters": median_int(iters),
        "reported_median": pct(reported, 0.5) if not any(map(math.isnan, reported)) else math.nan,
        "agree": agree, "n": len(qps), "obj_diff_max": obj_diff_max, "viol_max": viol_max,
        "failed": failed, "setup_median": pct(setups, 0.5),
    }


def dumped_stats(qps, key, obj_rtol, viol_tol):
    """Stats of a backend whose answers are in the dump ("ours", "clarabel_rs")."""
    times = [float(qp.__dict__[key]["solver_us_median"]) for qp in qps]
    iters = [int(qp.__dict__[key]["iterations"]) for qp in qps]
    agree, obj_diff_max, viol_max, failed = 0, 0.0, 0.0, 0
    for qp in qps:
        r = qp.__dict__[key]
        ours = float(qp.ours["objective"])
        if r["status"] in ("solved", "almost_solved"):
            d = abs(float(r["objective"]) - ours) / max(1.0, abs(ours))
            v = r["max_violation"]
            obj_diff_max, viol_max = max(obj_diff_max, d), max(viol_max, v)
            agree += d <= obj_rtol and v <= viol_tol
        else:
            failed += 1
    return {
        "median": pct(times, 0.5), "p99": pct(times, 0.99), "iters": median_int(iters),
        "reported_median": math.nan, "agree": agree, "n": len(qps),
        "obj_diff_max": obj_diff_max, "viol_max": viol_max, "failed": failed,
        "setup_median": math.nan,
    }


def print_line(name, horizon, s, ours_median):
    print(f"peer={name} horizon={horizon} solve_us_median={s['median']:.1f} "
          f"solve_us_p99={s['p99']:.1f} iterations_median={s['iters']} "
          f"ratio_to_ours={s['median'] / ours_median:.2f} agree={s['agree']}/{s['n']}")


def print_detail(name, horizon, s):
    rep = "nan" if math.isnan(s["reported_median"]) else f"{s['reported_median']:.1f}"
    setup = "nan" if math.isnan(s["setup_median"]) else f"{s['setup_median']:.1f}"
    print(f"detail peer={name} horizon={horizon} reported_solve_us_median={rep} "
          f"setup_us_median={setup} "
          f"failed={s['failed']} obj_rel_diff_max={s['obj_diff_max']:.2e} "
          f"violation_max={s['viol_max']:.2e}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dump", help="the folder written by solve_stats --dump")
    ap.add_argument("--peers", default=DEFAULT_PEERS,
                    help=f"comma-separated solvers (default: {DEFAULT_PEERS}; also osqp_polish)")
    ap.add_argument("--repeats", type=int, default=3, help="cold solves per QP (default 3)")
    ap.add_argument("--max-qps", type=int, default=0,
                    help="use only the first N QPs of each horizon (default: all)")
    ap.add_argument("--obj-rtol", type=float, default=1e-4,
                    help="objective agreement, relative to max(1, |ours|) (default 1e-4)")
    ap.add_argument("--viol-tol", type=float, default=1e-3,
                    help="largest constraint violation of an agreeing answer (default 1e-3)")
    ap.add_argument("--settings", action="store_true",
                    help="print each peer's version and settings first")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")

    names = [p for p in args.peers.split(",") if p]
    unknown = [p for p in names if p not in PEERS]
    if unknown:
        ap.error(f"unknown peer(s) {', '.join(unknown)}; known: {', '.join(PEERS)}")
    peers = []
    for p in names:
        try:
            peers.append(PEERS[p]())
        except ImportError as e:
            fail(f"peer {p}: {e} (scripts/peer-bench.sh installs the peers)", 1)

    try:
        dump = load_dump(args.dump)
    except DumpError as e:
        fail(str(e), 2)

    if args.settings:
        for p in peers:
            print(f"settings peer={p.name} version={p.version}: {p.settings_doc}")
        print()
    for h in HORIZONS:
        qps = dump[h][: args.max_qps] if args.max_qps > 0 else dump[h]
        ours = dumped_stats(qps, "ours", args.obj_rtol, args.viol_tol)
        rows = [("ours", ours), ("clarabel_rs", dumped_stats(qps, "clarabel_rs", args.obj_rtol,
                                                             args.viol_tol))]
        print_line("ours", h, ours, ours["median"])
        print_line("clarabel_rs", h, rows[1][1], ours["median"])
        sys.stdout.flush()
        for p in peers:
            s = bench_peer(p, qps, args.repeats, args.obj_rtol, args.viol_tol)
            rows.append((p.name, s))
            print_line(p.name, h, s, ours["median"])
            sys.stdout.flush()
        for name, s in rows:
            print_detail(name, h, s)
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
