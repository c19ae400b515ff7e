#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""The report of `tools/loopback --path-change DIR`.

Reads plant_fixed.json and plant_online.json (the plant's timelines of the
two anc live runs on a plant whose secondary paths change at change_at),
prints the attenuation before the change, over the last 2 s, and the first
time after the change the online run is back within 3 dB, and draws
fig_path_change_live.png (attenuation over the plant's time, both runs).
"""
import json
import math
import os
import sys


def timeline(path):
    with open(path) as f:
        plant = json.load(f)
    iv = [e for e in plant["timeline"] if e["client"] == "anc_live"][:-1]  # the last one outlives anc live
    return plant["change_at"], [e["t"] for e in iv], [e["total_db"] for e in iv]


def mean_db(t, a, t0, t1):
    v = [10 ** (x / 10) for ti, x in zip(t, a) if t0 < ti <= t1 and x is not None]
    return 10 * math.log10(sum(v) / len(v)) if v else float("nan")


def main(out):
    runs = {}
    for mode in ("fixed", "online"):
        runs[mode] = timeline(os.path.join(out, "plant_%s.json" % mode))
    change = runs["fixed"][0]
    summary = {"change_at": change}
    for mode, (_, t, a) in runs.items():
        before = mean_db(t, a, change - 2.0, change)
        end = mean_db(t, a, t[-1] - 2.0, t[-1])
        back = next((ti - change for ti, x in zip(t, a) if ti > change and x is not None and x <= before + 3.0), None)
        summary[mode] = {"before_db": before, "last_2s_db": end, "back_within_3db_s": back}
        print("path change, model %s: %.2f dB before the change, %.2f dB over the last 2 s, back within 3 dB %s"
              % (mode, before, end, "after %.1f s" % back if back is not None else "never"))
    with open(os.path.join(out, "path_change.json"), "w") as f:
        json.dump(summary, f, indent=1)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("path_change_report: matplotlib missing, no figure", file=sys.stderr)
        return
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for mode, (_, t, a) in runs.items():
        ax.plot(t, [math.nan if x is None else x for x in a], lw=1.2,
                label="identified model fixed" if mode == "fixed" else "online modelling")
    ax.axvline(change, color="r", lw=0.8, label="paths change (+3 samples, gain 0.7)")
    ax.set_xlabel("plant time [s]")
    ax.set_ylabel("attenuation, all nodes [dB]")
    ax.set_title("JACK loopback: secondary paths change under anc live")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig_path_change_live.png"), dpi=110)


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: path_change_report.py DIR")
    main(sys.argv[1])
