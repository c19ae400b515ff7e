#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Draws the figures of `anc experiment` from the CSVs it wrote.

Usage: /usr/bin/python3 tools/plot_experiment.py DIR

Draws every figure whose data file is present in DIR (Debian's
python3-matplotlib, Agg backend, no display needed). Each PNG is written
under a temporary name and renamed when complete.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LABELS = {
    "dmlms": "DMLMS (diffusion)",
    "centralized": "Centralized",
    "noncooperative": "Non-cooperative",
    "single_rate_dlms": "Single-rate DLMS (M2 = 0)",
    "dmlms_slow_rate": "DMLMS, update = slow_rate",
    "fxdmlms": "FxDMLMS (f64)",
    "fxdlms_single_rate": "FxDLMS single-rate (M2 = 0)",
    "fxlms_noncooperative": "Non-cooperative FxLMS",
    "fxdmlms_f32": "FxDMLMS (f32)",
    "fxdmlms_q15": "FxDMLMS (Q15)",
}
STEPSIZE_LABELS = {
    "fxdmlms": "FxDMLMS (Metropolis)",
    "centralized": "Centralized FxLMS",
    "fxlms_noncooperative": "Non-cooperative FxLMS",
    "fxdlms_single_rate": "FxDLMS single-rate (M2 = 0)",
}
E4_LABELS = {
    "fxdmlms": "FxDMLMS (own paths, the paper)",
    "adfxlms": "ADFxLMS (augmented diffusion)",
    "multichannel": "Multichannel FxLMS (centralized)",
    "none": "Own-path FxLMS, no exchange",
}
DPI = 100


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols = {k: [] for k in rows[0].keys()} if rows else {}
    for r in rows:
        for k, v in r.items():
            cols[k].append(float(v) if v != "" else None)
    return cols


def save(fig, path):
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    os.replace(tmp, path)


def topology(d, prefix, fig_name, title):
    nodes = read_csv(os.path.join(d, prefix + "_nodes.csv"))
    edges = read_csv(os.path.join(d, prefix + "_edges.csv"))
    fig, ax = plt.subplots(figsize=(5.2, 5.0))
    xs, ys = nodes["x"], nodes["y"]
    for a, b in zip(edges.get("a", []), edges.get("b", [])):
        a, b = int(a), int(b)
        ax.plot([xs[a], xs[b]], [ys[a], ys[b]], color="0.6", lw=1.0, zorder=1)
    ax.scatter(xs, ys, s=260, c="tab:blue", edgecolors="k", zorder=2)
    for k, (x, y) in enumerate(zip(xs, ys)):
        ax.text(x, y, str(k + 1), color="w", ha="center", va="center", fontsize=8, zorder=3)
    ax.set_xlim(-0.05, 1.05)
    ax.set_ylim(-0.05, 1.05)
    ax.set_aspect("equal")
    ax.set_xlabel("x position")
    ax.set_ylabel("y position")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    save(fig, os.path.join(d, fig_name))


def e1_variance_snr(d):
    nodes = read_csv(os.path.join(d, "e1_nodes.csv"))
    k = [int(v) + 1 for v in nodes["node"]]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    a1.bar(k, nodes["variance"], color="tab:blue")
    a1.set_ylabel(r"input variance $\sigma^2_{x,k}$")
    a1.set_title("E1: per-node input variance and SNR (Fig. 4)")
    a1.grid(True, axis="y", alpha=0.3)
    a2.bar(k, nodes["snr_db"], color="tab:orange")
    a2.set_ylabel(r"SNR of $z_k$ over $v_k$ [dB]")
    a2.set_xlabel("node k")
    a2.set_xticks(k)
    a2.grid(True, axis="y", alpha=0.3)
    save(fig, os.path.join(d, "fig4_e1_variance_snr.png"))


def e1_stepsize(d):
    c = read_csv(os.path.join(d, "e1_stepsize.csv"))
    mus = sorted(set(c["mu_fast"]))
    n = len(mus)
    for key, best_key, name, what in (
        ("emse_db", "best", "fig5_e1_stepsize.png", "steady-state EMSE (last 10 %)"),
        ("emse_all_db", "best_all", "fig5b_e1_stepsize_all.png", "EMSE averaged over all iterations"),
    ):
        grid = [[0.0] * n for _ in range(n)]
        best = None
        for m1, m2, v, b in zip(c["mu_fast"], c["mu_slow"], c[key], c[best_key]):
            i, j = mus.index(m1), mus.index(m2)
            grid[i][j] = v
            if b == 1:
                best = (i, j)
        fig, ax = plt.subplots(figsize=(6.4, 5.2))
        im = ax.imshow(grid, origin="lower", cmap="viridis_r", aspect="equal")
        for i in range(n):
            for j in range(n):
                ax.text(j, i, "%.1f" % grid[i][j], ha="center", va="center", fontsize=7,
                        color="w" if grid[i][j] > (min(map(min, grid)) + max(map(max, grid))) / 2 else "k")
        if best:
            ax.add_patch(plt.Rectangle((best[1] - 0.5, best[0] - 0.5), 1, 1, fill=False, ec="red", lw=2.5))
            ax.plot([], [], "s", mfc="none", mec="red", mew=2, label="best: μ1 = %g, μ2 = %g"
                    % (mus[best[0]], mus[best[1]]))
        p = mus.index(0.4) if 0.4 in mus else None
        if p is not None:
            ax.plot(p + 0.32, p + 0.3, "*", color="magenta", ms=9, label="paper's best (0.4, 0.4)")
        ax.set_xticks(range(n), ["%g" % m for m in mus])
        ax.set_yticks(range(n), ["%g" % m for m in mus])
        ax.set_xlabel(r"slow step size $\mu_2$")
        ax.set_ylabel(r"fast step size $\mu_1$")
        ax.set_title("E1: DMLMS %s [dB]" % what, fontsize=10)
        fig.colorbar(im, ax=ax, label="EMSE [dB]")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, fontsize=8)
        save(fig, os.path.join(d, name))


def curve_plot(d, c, cols, prefix, ylabel, title, name, extra=None, xlabel="iteration n"):
    fig, ax = plt.subplots(figsize=(7, 4.3))
    it = c["iteration"]
    for col in cols:
        key = col[len(prefix):]
        ax.plot(it, c[col], lw=1.2, label=LABELS.get(key, key))
    if extra:
        extra(ax, it)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2)
    save(fig, os.path.join(d, name))


def e1_learning(d):
    c = read_csv(os.path.join(d, "e1_learning.csv"))
    base = ["dmlms", "centralized", "noncooperative", "single_rate_dlms"]
    curve_plot(d, c, ["emse_db_" + b for b in base if "emse_db_" + b in c], "emse_db_", "network EMSE ζ(n) [dB]",
               "E1: learning curves, EMSE (Fig. 6)", "fig6_e1_emse.png")
    curve_plot(d, c, ["msd_db_" + b for b in base if "msd_db_" + b in c], "msd_db_", "network MSD [dB]",
               "E1: learning curves, MSD", "fig6b_e1_msd.png")
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for key, ax, what in (("emse_db_", a1, "EMSE ζ(n)"), ("msd_db_", a2, "MSD")):
        for b, lab in (("dmlms", "update = every_sample"), ("dmlms_slow_rate", "update = slow_rate")):
            if key + b in c:
                ax.plot(c["iteration"], c[key + b], lw=1.2, label=lab)
        ax.set_xlabel("iteration n")
        ax.set_ylabel("network %s [dB]" % what)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("E1: DMLMS adaptation schedule")
    save(fig, os.path.join(d, "fig6c_e1_update.png"))


def e3_variance(d):
    nodes = read_csv(os.path.join(d, "e3_nodes.csv"))
    k = [int(v) + 1 for v in nodes["node"]]
    fig, ax = plt.subplots(figsize=(6, 3.2))
    ax.bar(k, nodes["variance"], color="tab:blue")
    ax.set_xlabel("node k")
    ax.set_ylabel(r"noise-source variance $\sigma^2_k$")
    ax.set_xticks(k)
    ax.set_title("E3: per-node noise-source variance (Fig. 8)")
    ax.grid(True, axis="y", alpha=0.3)
    save(fig, os.path.join(d, "fig8_e3_variance.png"))


def e3_paths(d):
    p = read_csv(os.path.join(d, "e3_paths.csv"))
    z = read_csv(os.path.join(d, "e3_secondary_zeros.csv"))
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    taps = p["tap"]
    a1.stem([t - 0.1 for t, v in zip(taps, p["primary"]) if v is not None],
            [v for v in p["primary"] if v is not None], linefmt="C0-", markerfmt="C0o", basefmt=" ", label="P")
    a1.stem([t + 0.1 for t, v in zip(taps, p["secondary"]) if v is not None],
            [v for v in p["secondary"] if v is not None], linefmt="C1-", markerfmt="C1s", basefmt=" ", label="S")
    a1.axhline(0.0, color="k", lw=0.8)
    a1.set_xlabel("tap")
    a1.set_ylabel("amplitude")
    a1.set_title("E3: primary path P and secondary path S")
    a1.grid(True, alpha=0.3)
    a1.legend()
    t = [2 * math.pi * i / 256 for i in range(257)]
    a2.plot([math.cos(v) for v in t], [math.sin(v) for v in t], "k-", lw=0.8)
    mags = z.get("abs", [])
    inside = all(m < 1 for m in mags)
    a2.plot(z.get("re", []), z.get("im", []), "o", mfc="none", mec="C1", ms=8, mew=2, label="zeros of S")
    a2.set_aspect("equal")
    a2.set_xlabel("Re z")
    a2.set_ylabel("Im z")
    a2.set_title("zeros of S(z): %s" % ("minimum phase" if inside else "NOT minimum phase"))
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=8, loc="lower right")
    save(fig, os.path.join(d, "fig_e3_paths.png"))


def moving_average(v, w):
    """Centred moving average over w samples (shorter at the ends)."""
    out, acc, h = [], [0.0], w // 2
    for x in v:
        acc.append(acc[-1] + x)
    for i in range(len(v)):
        a, b = max(0, i - h), min(len(v), i + h + 1)
        out.append((acc[b] - acc[a]) / (b - a))
    return out


def e3_learning(d):
    c = read_csv(os.path.join(d, "e3_learning.csv"))
    floor = c["wiener_floor_db"][0]
    floor1 = c["wiener_floor_single_rate_db"][0]
    it = c["iteration"]
    smooth = 200

    def panel(ax, cols, zoom, single):
        if not zoom:
            ax.plot(it, c["primary_db"], color="0.6", lw=0.8, label="primary noise (no control)")
        start = len(it) // 2 if zoom else 0
        for col in cols:
            key = col[len("residual_db_"):]
            # Average in power, not in dB, then back to dB.
            lin = [10 ** (v / 10) for v in c[col]]
            y = [10 * math.log10(v) for v in moving_average(lin, smooth)] if zoom else c[col]
            ax.plot(it[start:], y[start:], lw=1.2, label=LABELS.get(key, key))
        ax.axhline(floor, color="k", ls="--", lw=1.2, label="Wiener floor, two-rate (%.2f dB)" % floor)
        if single:
            ax.axhline(floor1, color="k", ls=":", lw=1.2, label="Wiener floor, single-rate (%.2f dB)" % floor1)
        if zoom:
            ax.set_ylim(floor - 1.0, floor + 2.0)
            ax.set_title("steady state (%d-sample moving average)" % smooth, fontsize=10)
        else:
            ax.set_title("trial-averaged learning curves", fontsize=10)
        ax.set_xlabel("iteration n")
        ax.set_ylabel("network residual ρ(n) [dB]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)

    for cols, name, title, single in (
        ([k for k in ("residual_db_fxdmlms", "residual_db_fxdlms_single_rate", "residual_db_fxlms_noncooperative")
          if k in c], "fig9_e3_residual.png", "E3: ANC residual with the Wiener floor (Fig. 9)", True),
        ([k for k in ("residual_db_fxdmlms", "residual_db_fxdmlms_f32", "residual_db_fxdmlms_q15") if k in c],
         "fig9b_e3_kernels.png", "E3: FxDMLMS on each kernel", False),
    ):
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.3))
        panel(a1, cols, False, single)
        panel(a2, cols, True, single)
        fig.suptitle(title)
        save(fig, os.path.join(d, name))


def e3_stepsize(d):
    with open(os.path.join(d, "e3_stepsize.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    sweeps = []
    for r in rows:
        if r["sweep"] not in sweeps:
            sweeps.append(r["sweep"])
    fig, axes = plt.subplots(2, len(sweeps), figsize=(6 * len(sweeps), 7.5), sharex="col", squeeze=False)
    for col, sw in enumerate(sweeps):
        rs = [r for r in rows if r["sweep"] == sw]
        snr = rs[0]["error_snr_db"]
        mu_max = float(rs[0]["mu_max"])
        a_att, a_set = axes[0][col], axes[1][col]
        curves = []
        for r in rs:
            if r["curve"] not in curves:
                curves.append(r["curve"])
        for i, name in enumerate(curves):
            pts = [r for r in rs if r["curve"] == name]
            ok = [r for r in pts if int(r["diverged_trials"]) == 0]
            bad = [r for r in pts if int(r["diverged_trials"]) > 0]
            mk = "osD^"[i % 4]
            a_att.plot([float(r["mu"]) for r in ok], [float(r["attenuation_db"]) for r in ok], "-" + mk, ms=4,
                       lw=1.2, color="C%d" % i, label=STEPSIZE_LABELS.get(name, name))
            a_set.plot([float(r["mu"]) for r in ok], [float(r["settle_iterations"]) for r in ok], "-" + mk, ms=4,
                       lw=1.2, color="C%d" % i, label=STEPSIZE_LABELS.get(name, name))
            # Diverged points: a cross at the top of the panel, never averaged into the line.
            a_att.plot([float(r["mu"]) for r in bad], [0.96 - 0.04 * i] * len(bad), "x", color="C%d" % i, ms=8,
                       mew=2, transform=a_att.get_xaxis_transform(),
                       label=("%s: diverged" % STEPSIZE_LABELS.get(name, name)) if bad else None)
        floor = float(rs[0]["floor_attenuation_db"])
        a_att.axhline(floor, color="k", ls="--", lw=1.2, label="Wiener floor, two-rate (%.2f dB)" % floor)
        for ax in (a_att, a_set):
            ax.axvline(mu_max, color="0.4", ls=":", lw=1.2, label=r"$\mu_{max}$ of FxDMLMS (%.4g)" % mu_max)
            ax.set_xscale("log")
            ax.grid(True, which="both", alpha=0.3)
        a_set.set_yscale("log")
        trials = rs[0]["trials"]
        a_att.set_title(("noiseless error microphones" if not snr else "error-microphone SNR %s dB" % snr)
                        + ", %s trials" % trials, fontsize=10)
        a_att.set_ylabel("steady-state attenuation [dB]")
        a_set.set_ylabel("iterations to within 1 dB of own steady state")
        a_set.set_xlabel(r"step size $\mu_1 = \mu_2$")
        # One legend for both panels, in the settle panel's empty upper right.
        handles, labels = a_att.get_legend_handles_labels()
        a_set.legend(handles, labels, fontsize=7, loc="upper right")
    fig.suptitle("E3: FxDMLMS against the baselines over the step size")
    save(fig, os.path.join(d, "fig10_e3_stepsize.png"))


def e4_coupling(d):
    c = read_csv(os.path.join(d, "e4_coupling.csv"))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    x = c["coupling"]
    ax.plot(x, c["wiener_floor_db"], "k--", lw=1.2, label="multichannel Wiener floor")
    for key, label in E4_LABELS.items():
        y = c["attenuation_db_" + key]
        line, = ax.plot(x, y, marker="o", lw=1.2, label=label)
        for xi, yi, dv in zip(x, y, c["diverged_" + key]):
            if dv and dv > 0:
                ax.plot([xi], [yi], marker="x", ms=12, color=line.get_color())
                ax.annotate("diverged %d, watchdog" % dv, (xi, yi), fontsize=7, xytext=(4, 4),
                            textcoords="offset points")
    ax.set_xlabel("room.coupling (scale of every cross path s_lk, l != k)")
    ax.set_ylabel("attenuation A [dB] (steady state)")
    ax.set_title("E4: attenuation against acoustic coupling (x: trials the watchdog reset)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, os.path.join(d, "fig_e4_coupling.png"))


def e4_learning(d):
    c = read_csv(os.path.join(d, "e4_learning.csv"))
    it = c["iteration"]
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for key, label in [("primary", "primary noise (no control)")] + list(E4_LABELS.items()):
        col = "primary_db" if key == "primary" else "residual_db_" + key
        if col not in c:
            continue
        lin = [10 ** (v / 10) for v in c[col]]
        y = [10 * math.log10(v) for v in moving_average(lin, 200)]
        ax.plot(it, y, lw=1.2, label=label, color="0.6" if key == "primary" else None)
    ax.axhline(c["wiener_floor_db"][0], color="k", ls="--", lw=1.2,
               label="multichannel Wiener floor (%.2f dB)" % c["wiener_floor_db"][0])
    ax.set_xlabel("iteration n")
    ax.set_ylabel("residual ρ(n) [dB] (200-sample moving average)")
    ax.set_title("E4: learning curves at coupling 1")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, os.path.join(d, "fig_e4_learning.png"))


def e4_room(d):
    with open(os.path.join(d, "e4_layout.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    size = read_csv(os.path.join(d, "e4_room.csv"))
    edges = read_csv(os.path.join(d, "e4_edges.csv"))
    nodes = [r for r in rows if r["node"] != "source"]
    src = [r for r in rows if r["node"] == "source"][0]
    fig, ax = plt.subplots(figsize=(7, 5))
    lx, ly = size["size_x"][0], size["size_y"][0]
    ax.plot([0, lx, lx, 0, 0], [0, 0, ly, ly, 0], "k-", lw=1)
    sx = [float(r["speaker_x"]) for r in nodes]
    sy = [float(r["speaker_y"]) for r in nodes]
    for a, b in zip(edges.get("a", []), edges.get("b", [])):
        ax.plot([sx[int(a)], sx[int(b)]], [sy[int(a)], sy[int(b)]], color="0.7", lw=0.8)
    ax.plot(sx, sy, "s", color="tab:blue", label="loudspeaker")
    ax.plot([float(r["mic_x"]) for r in nodes], [float(r["mic_y"]) for r in nodes], "o", ms=4,
            color="tab:orange", label="error microphone")
    for r in nodes:
        ax.annotate(r["node"], (float(r["speaker_x"]), float(r["speaker_y"])), xytext=(4, 4),
                    textcoords="offset points", fontsize=8)
    ax.plot([float(src["speaker_x"])], [float(src["speaker_y"])], "*", ms=14, color="tab:red",
            label="noise source (reference)")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("E4: room layout (top view) and the communication graph")
    ax.legend(fontsize=8, loc="upper right")
    save(fig, os.path.join(d, "fig_e4_room.png"))


def path_change(d):
    c = read_csv(os.path.join(d, "path_change.csv"))
    ev = read_csv(os.path.join(d, "path_change_event.csv"))
    t = c["time_s"]
    at = ev["change_at_s"][0]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    a1.plot(t, c["attenuation_db_fixed"], lw=1.2, label="fixed ŝ (identified before the change)")
    a1.plot(t, c["attenuation_db_online"], lw=1.2, label="online modelling")
    a1.plot(t, c["attenuation_db_ideal_before"], lw=1, ls="--", color="0.5", label="true model, no noise: old plant")
    a1.plot(t, c["attenuation_db_ideal_after"], lw=1, ls=":", color="0.2", label="true model, no noise: new plant")
    top = max(5.0, min(30.0, max(c["attenuation_db_fixed"]) + 2))
    a1.set_ylim(min(min(c["attenuation_db_ideal_before"]), min(c["attenuation_db_online"])) - 3, top)
    a1.set_ylabel("attenuation 10 log10(Σe²/Σd²) [dB]")
    a1.set_title("Path change at %g s: +%d samples, gain %g" % (at, ev["extra_delay"][0], ev["gain"][0]))
    a2.plot(t, c["model_error_db_fixed"], lw=1.2, label="fixed ŝ")
    a2.plot(t, c["model_error_db_online"], lw=1.2, label="online ŝ")
    a2.axhline(-20, color="k", ls="--", lw=0.8, label="-20 dB")
    a2.set_ylabel("model error ‖s − ŝ‖²/‖s‖² [dB]")
    a2.set_xlabel("time [s]")
    for ax in (a1, a2):
        ax.axvline(at, color="r", lw=0.8)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    save(fig, os.path.join(d, "fig_path_change.png"))


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_experiment.py DIR")
    d = sys.argv[1]
    have = lambda f: os.path.exists(os.path.join(d, f))  # noqa: E731
    if have("e1_nodes.csv"):
        topology(d, "e1", "fig3_e1_topology.png", "E1: network topology (Fig. 3)")
        e1_variance_snr(d)
    if have("e1_stepsize.csv"):
        e1_stepsize(d)
    if have("e1_learning.csv"):
        e1_learning(d)
    if have("e3_nodes.csv"):
        topology(d, "e3", "fig7_e3_topology.png", "E3: network topology (Fig. 7)")
        e3_variance(d)
        e3_paths(d)
    if have("e3_learning.csv"):
        e3_learning(d)
    if have("e3_stepsize.csv"):
        e3_stepsize(d)
    if have("e4_coupling.csv"):
        e4_coupling(d)
    if have("e4_learning.csv"):
        e4_learning(d)
    if have("e4_layout.csv"):
        e4_room(d)
    if have("path_change.csv"):
        path_change(d)


if __name__ == "__main__":
    main()
