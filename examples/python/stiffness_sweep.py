"""Sweep the arm's pitch stiffness k2 with short runs and plot the ZMP margin.

Each stiffness runs a short cross-diagonal crawl with 2 kg on the damped arm, stepped from
Python so that the ZMP margin is recorded at every physics step; the figure shows the margin
over time per stiffness and its mean after the transient.

Usage: python examples/python/stiffness_sweep.py [OUT_DIR] [--duration S]
Writes OUT_DIR/stiffness_sweep.png (OUT_DIR defaults to out/python) and prints one line a
stiffness.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import pacc  # noqa: E402

STIFFNESS_NM_PER_RAD = [10.0, 20.0, 40.0]


def margin_series(k2_nm_per_rad: float, duration_s: float):
    """(time_s, zmp_margin_m, summary) of one run with the arm's k2 set."""
    scenario = {
        "name": f"k2_{k2_nm_per_rad:g}",
        "gait": "cdc",
        "payload_kg": 2.0,
        "duration_s": duration_s,
        "transient_s": min(2.0, duration_s / 2),
        "arm": {"preset": "damped", "k2_nm_per_rad": k2_nm_per_rad},
    }
    episode = pacc.Episode(scenario)
    times, margins = [], []
    while episode.step() is None:
        m = episode.zmp_margin_m
        times.append(episode.time_s)
        margins.append(np.nan if m is None else m)
    return np.array(times), np.array(margins), episode.finish()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out_dir", nargs="?", default="out/python")
    parser.add_argument("--duration", type=float, default=5.0, help="simulated seconds a run")
    args = parser.parse_args()
    out = pathlib.Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)

    fig, (ax_t, ax_m) = plt.subplots(1, 2, figsize=(10, 3.6), gridspec_kw={"width_ratios": [3, 1]})
    means = []
    for k2 in STIFFNESS_NM_PER_RAD:
        t, m, summary = margin_series(k2, args.duration)
        mean_m = summary["zmp_margin_mean_m"]
        means.append(mean_m)
        print(f"k2={k2:g} N m/rad outcome={summary['outcome']} zmp_margin_mean_m={mean_m:.4f} "
              f"zmp_margin_min_m={summary['zmp_margin_min_m']:.4f}")
        ax_t.plot(t, m, lw=0.8, label=f"k2 = {k2:g} N m/rad")
    ax_t.axhline(0.0, color="k", lw=0.6)
    ax_t.set_xlabel("time (s)")
    ax_t.set_ylabel("ZMP margin (m)")
    ax_t.legend(fontsize=8)
    ax_m.bar([f"{k:g}" for k in STIFFNESS_NM_PER_RAD], means, color="tab:blue")
    ax_m.set_xlabel("k2 (N m/rad)")
    ax_m.set_ylabel("mean margin after transient (m)")
    fig.suptitle("Cross-diagonal crawl, 2 kg, damped arm: ZMP margin against the arm's k2")
    fig.tight_layout()
    path = out / "stiffness_sweep.png"
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
