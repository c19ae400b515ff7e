#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""FxDMLMS against non-cooperative FxLMS on the paper's E3 scenario.

Runs both controllers with anc.Engine on the E3 signals (anc.scenario.e3),
averages the residual over nodes and trials, and plots the learning curves
with the Wiener floor. Usage (from a build tree):

    PYTHONPATH=build/python python3 python/examples/e3_compare.py --trials 5 --out e3_compare.png
"""

import argparse

import numpy as np

import anc


def residual(config, sc, kernel):
    """(1/N) Σ_k e_k(n)² of one run, in d's units."""
    dtype = np.float32 if kernel == "f32" else np.float64
    x, d = sc.x.astype(dtype), sc.d.astype(dtype)
    e, _ = anc.Engine(config, kernel=kernel).process(x, d)
    return np.mean(e.astype(np.float64) ** 2, axis=0)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=7)
    p.add_argument("--trials", type=int, default=5)
    p.add_argument("--frames", type=int, default=20000)
    p.add_argument("--kernel", default="f32", choices=["f32", "f64"])
    p.add_argument("--out", default="e3_compare.png")
    a = p.parse_args()

    curves = {"FxDMLMS (diffusion)": 0.0, "FxLMS, non-cooperative": 0.0}
    primary = 0.0
    for t in range(a.trials):
        sc = anc.scenario.e3(seed=a.seed, trial=t, frames=a.frames)
        tables = sc.config.to_dict()
        tables["network"]["combination"] = "none"  # every node on its own
        alone = anc.Config.from_dict(tables)
        curves["FxDMLMS (diffusion)"] += residual(sc.config, sc, a.kernel) / a.trials
        curves["FxLMS, non-cooperative"] += residual(alone, sc, a.kernel) / a.trials
        primary += np.mean(sc.d ** 2, axis=0) / a.trials

    tail = slice(-max(1, a.frames // 10), None)
    for name, c in curves.items():
        print(f"{name}: steady-state residual {10 * np.log10(c[tail].mean()):.2f} dB "
              f"({10 * np.log10(c[tail].mean() / primary[tail].mean()):.2f} dB attenuation)")
    print(f"Wiener floor (two-rate): {10 * np.log10(sc.mean_floor):.2f} dB")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    smooth = np.ones(200) / 200  # a moving average over 200 iterations
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(10 * np.log10(np.convolve(primary, smooth, "valid")), color="0.6", label="primary noise")
    for name, c in curves.items():
        ax.plot(10 * np.log10(np.convolve(c, smooth, "valid")), label=name)
    ax.axhline(10 * np.log10(sc.mean_floor), color="k", linestyle="--", label="Wiener floor")
    ax.set_xlabel("iteration n")
    ax.set_ylabel("residual ρ(n) [dB]")
    ax.set_title(f"E3, {a.trials} trial(s), kernel {a.kernel}")
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
