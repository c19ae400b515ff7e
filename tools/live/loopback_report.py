# SPDX-License-Identifier: Apache-2.0
"""Figures of one tools/loopback run, from the files it leaves in DIR.

Reads plant.json (the room's truth and its timeline), secondary.txt (from
anc identify) and live.json (anc live's summary); prints the identified
delay against the known one, the secondary-path model error (the coupled
room: per mic over its row of N paths, over the whole N x N matrix and over
the cross paths alone), the attenuation
per node and in total after convergence (the plant's own e and d powers over
the last third of the anc_live period, energy ratio 10 log10(sum e^2 / sum d^2)),
the loop latency and the callback times; writes DIR/loopback.json.
"""
import json
import math
import sys


def bulk(h):
    peak = max(abs(v) for v in h)
    return next(i for i, v in enumerate(h) if abs(v) >= 0.5 * peak)


def main(out):
    plant = json.load(open(f"{out}/plant.json"))
    live = json.load(open(f"{out}/live.json"))
    rows = [[float(v) for v in line.replace(",", " ").split()]
            for line in open(f"{out}/secondary.txt") if line.strip() and not line.startswith("#")]
    n, period = plant["nodes"], plant["period"]
    expected = plant["secondary_bulk_delay"] + period
    coupled = bool(plant.get("coupled"))

    def misfit(s_hat, true):  # (squared error, energy of the truth) with the JACK loop's one period
        true = [0.0] * period + true
        true = (true + [0.0] * len(s_hat))[:len(s_hat)]
        return sum((a - b) ** 2 for a, b in zip(s_hat, true)), sum(b * b for b in true)

    def db(num, den):
        return 10 * math.log10(max(num, 1e-30) / den)

    delays, errors = [], []
    matrix_error = cross_error = None
    if coupled:
        # secondary.txt has N² rows l·N + k (ŝ_lk); the error per mic l is
        # over its whole row of paths, the matrix's over all of them.
        if len(rows) != n * n:
            raise SystemExit(f"loopback: {out}/secondary.txt has {len(rows)} rows; the coupled room needs {n * n}")
        fit = [misfit(rows[lk], plant["secondary_matrix"][lk]) for lk in range(n * n)]
        for l in range(n):
            row = fit[l * n:(l + 1) * n]
            errors.append(db(sum(a for a, _ in row), sum(b for _, b in row)))
            delays.append(bulk(rows[l * n + l]))
        matrix_error = db(sum(a for a, _ in fit), sum(b for _, b in fit))
        cross = [fit[lk] for lk in range(n * n) if lk // n != lk % n]
        cross_error = db(sum(a for a, _ in cross), sum(b for _, b in cross))
    else:
        for k, s_hat in enumerate(rows):
            num, den = misfit(s_hat, plant["secondary"][k if len(plant["secondary"]) > 1 else 0])
            delays.append(bulk(s_hat))
            errors.append(db(num, den))
    iv = [e for e in plant["timeline"] if e["client"] == "anc_live"][1:-1]  # drop partial intervals
    tail_all = iv[len(iv) * 2 // 3:]
    # Steady state: the intervals without a JACK xrun (an xrun misaligns the
    # loop for a period, a glitch of the sandbox's scheduling, not of ANC).
    tail = [e for e in tail_all if e.get("xruns", 0) == 0] or tail_all

    def attenuation(intervals):
        att, sd, se = [], 0.0, 0.0
        for k in range(n):
            d = sum(10 ** (e["d_db"][k] / 10) for e in intervals)
            e2 = sum(10 ** (e["e_db"][k] / 10) for e in intervals)
            att.append(10 * math.log10(max(e2, 1e-30) / d))
            sd, se = sd + d, se + e2
        return att, 10 * math.log10(max(se, 1e-30) / sd)

    att, total = attenuation(tail)
    att_all, total_all = attenuation(tail_all)
    median = sorted(e["total_db"] for e in tail_all)[len(tail_all) // 2] if tail_all else 0.0
    cb = live["callback_us"]
    res = {
        "schema": 1,  # tests/json_reports.py lists the fields
        "source": plant["source"], "sample_rate": plant["sample_rate"], "period": period, "nodes": n,
        "coupled": coupled, "identified_delay": delays, "expected_delay": expected, "model_error_db": errors,
        "matrix_model_error_db": matrix_error, "cross_model_error_db": cross_error,
        "latency_samples": [d - plant["secondary_bulk_delay"] for d in delays],
        "attenuation_db": att, "total_attenuation_db": total, "median_interval_total_db": median,
        "attenuation_with_xruns_db": att_all, "total_with_xruns_db": total_all,
        "tail_seconds": len(tail) * 0.5, "tail_seconds_with_xruns": len(tail_all) * 0.5,
        "xrun_free_seconds": sum(1 for e in tail_all if e.get("xruns", 0) == 0) * 0.5,
        "callback_us": cb, "period_us": live["period_us"], "live_xruns": live["xruns"],
        "plant_xruns": plant["xruns"], "watchdog_resets": live["watchdog_resets"],
        "recoveries": live.get("recoveries", 0), "mu_end": [live.get("mu_fast"), live.get("mu_slow")],
        "nonfinite_outputs": live["nonfinite_outputs"], "live_ok": live["ok"], "plant_ok": plant["ok"],
    }
    json.dump(res, open(f"{out}/loopback.json", "w"), indent=2)
    p = live["period_us"] or 1.0
    print(f"loopback: {plant['source']} noise, {n} nodes, {plant['sample_rate']:.0f} Hz, period {period}")
    print(f"  identified bulk delay: {delays} samples (expected {expected} = plant secondary "
          f"{plant['secondary_bulk_delay']} + JACK period {period}); model error "
          + ", ".join(f"{e:.1f}" for e in errors) + " dB" + (" per mic (its row of N paths)" if coupled else ""))
    if coupled:
        print(f"  coupled room: the identified N x N matrix, model error {matrix_error:.1f} dB over all "
              f"{n * n} paths, {cross_error:.1f} dB over the {n * n - n} cross paths alone")
    print(f"  loop latency (engine output -> plant -> engine input): {res['latency_samples']} samples; "
          "the engine computes y(n) from x(n), adding none")
    print("  attenuation after convergence (%.1f xrun-free s of the last %.1f s): " % (
          res["tail_seconds"], res["tail_seconds_with_xruns"])
          + " ".join(f"node {k + 1} {a:.1f} dB" for k, a in enumerate(att)) + f" | total {total:.1f} dB")
    print("  including the xrun intervals: " + " ".join(f"{a:.1f}" for a in att_all)
          + f" | total {total_all:.1f} dB (median interval {median:.1f} dB)")
    print(f"  callback: p50 {cb['p50']:.1f} us, p99 {cb['p99']:.1f} us, max {cb['max']:.1f} us = "
          f"{cb['p50'] / p:.3f} / {cb['p99'] / p:.3f} / {cb['max'] / p:.3f} of the {p:.0f} us period")
    print(f"  xruns: live {live['xruns']}, plant {plant['xruns']}; watchdog resets {live['watchdog_resets']}, "
          f"non-finite outputs {live['nonfinite_outputs']}; divergence recoveries {res['recoveries']} "
          f"(steps at the end {res['mu_end'][0]}, {res['mu_end'][1]})")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else ".")
