"""The cost of stepping an episode from Python against the Rust loop (a benchmark, not a test).

Runs the same scenario (default: scenarios/cdc_2kg.toml for 10 s, no files) four ways in one
process and prints the wall time per physics step:

- rust:        `pacc.run`, the Rust episode loop (the CLI's loop), GIL released throughout;
- step(100):   `Episode.step(100)` from Python, 100 steps a call;
- step():      `Episode.step()` from Python, one call a step;
- step()+read: one call a step, reading `zmp_margin_m` and `torques_nm` after each;

and, apart, the cost of the calls alone: `step(0)` (dispatch plus releasing and taking back
the GIL, no physics) and reading `zmp_margin_m` and `torques_nm`, per call.

Usage: python pacc-py/bench/step_cost.py [SCENARIO] [--duration S] [--repeats N]
The episodes are deterministic (same seed, same steps), so the differences are the cost of
the calls; the best of N repeats is reported.
"""

import argparse
import pathlib
import time
import warnings

import pacc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def rust_loop(scenario, duration_s):
    summary = pacc.run(scenario, duration_s=duration_s)
    return summary["wall_time_s"], summary["steps"]


def python_loop(scenario, duration_s, batch=1, read=False):
    ep = pacc.Episode(scenario, duration_s=duration_s)
    steps = 0
    start = time.perf_counter()
    if read:
        while ep.step() is None:
            ep.zmp_margin_m
            ep.torques_nm
            steps += 1
    else:
        while ep.step(batch) is None:
            steps += batch
    wall_s = time.perf_counter() - start
    return wall_s, ep.finish()["steps"]


def call_cost(scenario, calls=200_000):
    """Per-call wall time, us, of step(0) and of reading the margin and the torques."""
    ep = pacc.Episode(scenario, duration_s=1.0)
    ep.step(10)
    costs = {}
    for name, call in (("step(0)", lambda: ep.step(0)),
                       ("zmp_margin_m", lambda: ep.zmp_margin_m),
                       ("torques_nm", lambda: ep.torques_nm)):
        start = time.perf_counter()
        for _ in range(calls):
            call()
        costs[name] = (time.perf_counter() - start) / calls * 1e6
    ep.finish()
    return costs


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", default=str(ROOT / "scenarios" / "cdc_2kg.toml"))
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    # A shortened run halves its transient with a warning, as the CLI does: expected here.
    warnings.simplefilter("ignore", UserWarning)
    ways = [
        ("rust", lambda: rust_loop(args.scenario, args.duration)),
        ("step(100)", lambda: python_loop(args.scenario, args.duration, batch=100)),
        ("step()", lambda: python_loop(args.scenario, args.duration)),
        ("step()+read", lambda: python_loop(args.scenario, args.duration, read=True)),
    ]
    results = {}
    for _ in range(args.repeats):
        for name, way in ways:
            wall_s, steps = way()
            us = wall_s / steps * 1e6
            results[name] = min(results.get(name, us), us)
    base = results["rust"]
    print(f"scenario={args.scenario} duration_s={args.duration} repeats={args.repeats}")
    print(f"{'way':<12} {'us/step':>9} {'vs rust':>9}")
    for name, _ in ways:
        print(f"{name:<12} {results[name]:9.1f} {results[name] - base:+9.1f}")
    print("calls alone (us/call): " + ", ".join(
        f"{name} {us:.2f}" for name, us in call_cost(args.scenario).items()))


if __name__ == "__main__":
    main()
