# SPDX-License-Identifier: Apache-2.0
"""The simulator from Python: scenarios, the Wiener floor, the experiments
against `anc experiment`, and the example."""

import csv
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import anc
from conftest import run_anc

HERE = os.path.dirname(os.path.abspath(__file__))


def test_e3_learning_equals_the_cli_csv(tmp_path, anc_exe):
    r = run_anc(anc_exe, "experiment", "e3-learning", "--trials", 2, "--out", tmp_path, "--no-plot", "--threads", 2)
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "e3_learning.csv") as f:
        rows = list(csv.reader(f))
    header, rows = rows[0], rows[1:]

    got = anc.experiment("e3-learning", trials=2, threads=1)  # another thread count: the same numbers
    curves = got["curves"]
    # The CSV has 10·log10 of each curve at 6 decimals (math.log10 is the C library's log10).
    names = {"primary_db": "primary", "wiener_floor_db": "wiener_floor",
             "wiener_floor_single_rate_db": "wiener_floor_single_rate"}
    assert len(header) == 1 + len(curves)
    for col, name in enumerate(header[1:], start=1):
        key = names.get(name, name.replace("residual_db_", "residual_"))
        curve = curves[key]
        assert len(curve) == len(rows) == 20000
        want = [row[col] for row in rows]
        assert [f"{10 * math.log10(v):.6f}" for v in curve] == want, name
    s = got["summary"]
    assert s["trials"] == 2 and s["skipped"] == []
    assert set(s["steady_state"]) == {"primary", "fxdmlms", "fxdlms_single_rate", "fxlms_noncooperative",
                                      "fxdmlms_f32", "fxdmlms_q15"}


def test_scenario_e3_with_its_config_reproduces_the_experiment():
    frames = 3000
    sc = anc.scenario.e3(seed=7, trial=0, frames=frames, floor_record=20000)
    assert sc.x.shape == sc.d.shape == (10, frames) and sc.x.dtype == np.float64
    assert sc.primary.shape == (16,) and sc.secondary.shape == (8,)
    np.testing.assert_allclose(np.sum(sc.primary ** 2), 1.0, rtol=1e-12)  # unit energy
    # d = P ∗ x, node by node (a direct convolution as the reference).
    for k in range(10):
        np.testing.assert_allclose(sc.d[k], np.convolve(sc.x[k], sc.primary)[:frames], rtol=1e-12, atol=1e-12)
    assert sc.config.nodes == 10 and sc.config.kernel == "f64"

    ex = anc.experiment("e3-learning", trials=1, iterations=frames)["curves"]

    def node_mean(v):  # (1/N) Σ_k v_k², summed in node order as the experiment does
        acc = np.zeros(v.shape[1])
        for k in range(v.shape[0]):
            acc += v[k] ** 2
        return acc * (1 / v.shape[0])

    e, _ = anc.Engine(sc.config).process(sc.x, sc.d)
    np.testing.assert_array_equal(node_mean(e), ex["residual_fxdmlms"])
    tables = sc.config.to_dict()
    tables["network"]["combination"] = "none"
    e, _ = anc.Engine(anc.Config.from_dict(tables)).process(sc.x, sc.d)
    np.testing.assert_array_equal(node_mean(e), ex["residual_fxlms_noncooperative"])
    primary = np.zeros(frames)
    for k in range(10):
        primary += sc.d[k] ** 2 * (1 / 10)
    np.testing.assert_array_equal(primary, ex["primary"])


def test_wiener_floor_closed_forms():
    c = anc.Config.from_dict({"network": {"nodes": 1}, "filter": {"fast_taps": 4, "slow_taps": 2},
                              "paths": {"secondary": [1.0]}})
    rng = np.random.default_rng(3)
    x = rng.standard_normal(50000)
    # d in the span of the controller (d = 0.5 x(n) − 0.25 x(n−2), s = 1): the floor is zero.
    d = 0.5 * x - 0.25 * np.concatenate([[0, 0], x[:-2]])
    r = anc.wiener_floor(x, d, [1.0], c, skip=16)
    assert r["floor_power"] < 1e-12 * r["d_power"]
    np.testing.assert_allclose(r["theta"][:4], [0.5, 0, -0.25, 0], atol=1e-9)
    # d independent of x: nothing to cancel, the floor is E[d²] within the
    # estimate's spread (M1 + M2 = 6 fitted parameters on 50000 samples).
    d = rng.standard_normal(50000)
    r = anc.wiener_floor(x, d, [1.0], c)
    assert abs(r["floor_power"] / r["d_power"] - 1) < 1e-3
    assert r["attenuation_db"] == pytest.approx(10 * math.log10(r["floor_power"] / r["d_power"]))
    with pytest.raises(ValueError, match="same length"):
        anc.wiener_floor(x, d[:10], [1.0], c)


def test_scenario_e1():
    sc = anc.scenario.e1(seed=7)
    assert sc.variance.shape == (20,) and ((0.1 <= sc.variance) & (sc.variance <= 0.4)).all()
    assert ((10 <= sc.snr_db) & (sc.snr_db <= 30)).all()
    np.testing.assert_allclose(np.sum(sc.w_opt ** 2) + np.sum(sc.h_opt ** 2), 1.0, rtol=1e-12)
    assert sc.graph["positions"].shape == (20, 2) and len(sc.graph["degree"]) == 20


def test_scenario_e1_signals():
    frames = 4000
    sc = anc.scenario.e1(seed=7, trial=3, frames=frames)
    assert sc.x.shape == sc.z.shape == sc.d.shape == (20, frames) and sc.trial == 3
    # Per node: E[x²] = σ²_k, E[z²] = σ²_k · output_gain, E[(d − z)²] = σ²_v,k;
    # 4000 samples: a relative standard error of √(2/4000) ≈ 2.2 % (4.5 σ below).
    np.testing.assert_allclose(np.mean(sc.x ** 2, axis=1), sc.variance, rtol=0.1)
    np.testing.assert_allclose(np.mean(sc.z ** 2, axis=1) / (sc.variance * sc.output_gain), 1, atol=0.15)
    np.testing.assert_allclose(np.mean((sc.d - sc.z) ** 2, axis=1), sc.noise_variance, rtol=0.1)
    # The signals of the experiment's trial: its first EMSE sample (all weights
    # zero, y = 0) is (1/N) Σ_k z_k(0)², bit for bit; trial 0 here.
    first = anc.scenario.e1(seed=7, trial=0, frames=50)
    ex = anc.experiment("e1-learning", trials=1, iterations=50)["curves"]
    acc = 0.0
    for k in range(20):
        acc += first.z[k, 0] ** 2
    assert ex["emse_dmlms"][0] == acc * (1 / 20)
    assert not np.array_equal(first.x, anc.scenario.e1(seed=7, trial=1, frames=50).x)


def test_e3_stepsize_equals_the_cli_csv(tmp_path, anc_exe):
    it = 2000
    r = run_anc(anc_exe, "experiment", "e3-stepsize", "--trials", 2, "--iterations", it, "--out", tmp_path,
                "--no-plot", "--threads", 2)
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "e3_stepsize.csv") as f:
        rows = list(csv.DictReader(f))
    for tag, snr in (("clean", None), ("snr20", 20)):
        got = anc.experiment("e3-stepsize", trials=2, iterations=it, threads=1, error_snr=snr)
        c, s = got["curves"], got["summary"]
        want = [row for row in rows if row["sweep"] == tag]
        names = list(s["labels"])
        assert names == ["fxdmlms", "centralized", "fxlms_noncooperative", "fxdlms_single_rate"]
        assert len(want) == len(names) * len(c["mu"])
        for row in want:
            i = [f"{m:.17g}" for m in c["mu"]].index(row["mu"])
            n = row["curve"]
            assert f"{s['mu_max']:.17g}" == row["mu_max"]
            assert int(row["diverged_trials"]) == c["diverged_trials_" + n][i]
            assert int(row["watchdog_resets"]) == c["watchdog_resets_" + n][i]
            if row["attenuation_db"]:
                assert f"{10 * math.log10(c['residual_' + n][i] / s['primary']):.6f}" == row["attenuation_db"]
                assert f"{c['settle_' + n][i]:.0f}" == row["settle_iterations"]
            else:
                assert math.isnan(c["residual_" + n][i])
        assert s["probes"][0]["mu"] == 0.0025 and s["probes"][0]["converged"]


def test_e4_coupling_equals_the_cli_csv(tmp_path, anc_exe):
    it = 3000
    r = run_anc(anc_exe, "experiment", "e4-coupling", "--trials", 1, "--iterations", it, "--out", tmp_path,
                "--no-plot", "--threads", 2)
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "e4_coupling.csv") as f:
        rows = list(csv.DictReader(f))
    got = anc.experiment("e4-coupling", trials=1, iterations=it, threads=1)
    c, s = got["curves"], got["summary"]
    assert [f"{v:.17g}" for v in c["coupling"]] == [row["coupling"] for row in rows]
    assert [f"{v:.6f}" for v in c["wiener_floor_db"]] == [row["wiener_floor_db"] for row in rows]
    for n in ("fxdmlms", "adfxlms", "multichannel", "none"):
        assert [f"{v:.6f}" for v in c["attenuation_db_" + n]] == [row["attenuation_db_" + n] for row in rows], n
        assert s["watchdog_resets"][n] == [int(row["resets_" + n]) for row in rows], n
        assert len(c["residual_" + n]) == it
    # The scenario on its own has the experiment's room and floors.
    sc = anc.scenario.e4(seed=7)
    np.testing.assert_array_equal(sc.floor_db, s["scenario"]["floor_db"])
    n = sc.graph["degree"].__len__()
    assert n == 8 and sc.primary.shape[0] == n and all(m.shape[0] == n * n for m in sc.secondary)
    assert np.all(sc.secondary[0][[l * n + k for l in range(n) for k in range(n) if l != k]] == 0)  # coupling 0


def test_experiment_bad_name():
    assert anc.EXPERIMENTS == ("e1-topology", "e1-stepsize", "e1-learning", "e3-topology", "e3-learning",
                               "e3-stepsize", "e4-coupling", "path-change")
    with pytest.raises(ValueError, match="fixed length"):
        anc.experiment("path-change", iterations=100)
    with pytest.raises(ValueError, match="unknown name 'e9' .*path-change"):
        anc.experiment("e9")
    with pytest.raises(ValueError, match="E3 experiments only"):
        anc.experiment("e1-learning", error_snr=20)
    with pytest.raises(ValueError, match="lo <= hi"):
        anc.experiment("e3-learning", error_snr=(30, 20))


def test_example_runs(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "e3.png"
    r = subprocess.run([sys.executable, os.path.join(HERE, "..", "examples", "e3_compare.py"), "--frames", "2000",
                        "--trials", "1", "--out", str(out)], capture_output=True, text=True, env={**os.environ,
                        "MPLBACKEND": "Agg"})
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 0
    assert "FxDMLMS" in r.stdout


def test_the_example_of_docs_python_md_runs(capsys):
    with open(os.path.join(HERE, "..", "..", "docs", "python.md")) as f:
        text = f.read()
    start = text.index("```python\n") + len("```python\n")
    exec(compile(text[start:text.index("```", start)], "docs/python.md", "exec"), {})
    assert "attenuation" in capsys.readouterr().out
