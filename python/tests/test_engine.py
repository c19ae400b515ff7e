# SPDX-License-Identifier: Apache-2.0
"""anc.Engine and anc.process_file against `anc process`, block splits, bad
input and the GIL."""

import threading

import numpy as np
import pytest

import anc
from conftest import DTYPES, read_wav, run_anc, signals, small_tables, write_wav

KERNELS = ["f32", "f64", "q15"]


@pytest.mark.parametrize("kernel", KERNELS)
def test_process_equals_anc_process_bit_for_bit(tmp_path, anc_exe, kernel):
    dtype = DTYPES[kernel]
    nodes, frames = 4, 5000
    c = anc.Config.from_dict(small_tables(nodes, kernel), name=str(tmp_path / "c.toml"))
    (tmp_path / "c.toml").write_text(c.to_toml())
    x, d = signals(nodes, frames, dtype)
    write_wav(tmp_path / "in.wav", np.concatenate([x, d]))  # x_1..x_N, d_1..d_N
    r = run_anc(anc_exe, "process", "--config", tmp_path / "c.toml", tmp_path / "in.wav", tmp_path / "cli.wav",
                "--anti-noise", tmp_path / "cli_y.wav", "--quiet")
    assert r.returncode == 0, r.stderr
    e_cli, y_cli = read_wav(tmp_path / "cli.wav"), read_wav(tmp_path / "cli_y.wav")
    assert e_cli.dtype == dtype and e_cli.shape == (nodes, frames)

    e, y = anc.Engine(c).process(x, d)  # one call; the CLI ran blocks of 64
    np.testing.assert_array_equal(e, e_cli)
    np.testing.assert_array_equal(y, y_cli)
    assert np.mean(e[:, -500:].astype(float) ** 2) < 0.1 * np.mean(d[:, -500:].astype(float) ** 2)  # it cancels

    s = anc.process_file(anc.Config.from_toml(str(tmp_path / "c.toml")), tmp_path / "in.wav", tmp_path / "py.wav")
    np.testing.assert_array_equal(read_wav(tmp_path / "py.wav"), e_cli)
    assert s["kernel"] == kernel and s["frames"] == frames and s["nodes"] == nodes
    assert s["watchdog_resets"] == 0


@pytest.mark.parametrize("kernel", KERNELS)
def test_random_chunks_equal_one_call(kernel):
    dtype = DTYPES[kernel]
    c = anc.Config.from_dict(small_tables(3, kernel))
    x, d = signals(3, 6000, dtype, seed=2)
    e1, y1 = anc.Engine(c).process(x, d)

    engine = anc.Engine(c)
    e = np.zeros_like(x)
    y = np.zeros_like(x)
    rng = np.random.default_rng(5)
    start = 0
    while start < x.shape[1]:
        n = int(rng.integers(0, 300))  # 0 too: an empty block is a no-op
        stop = min(start + n, x.shape[1])
        # Column slices of the whole arrays: rows at a stride, no copies.
        out = (e[:, start:stop], y[:, start:stop])
        got = engine.process(x[:, start:stop], d[:, start:stop], out=out)
        assert got[0] is out[0] and got[1] is out[1]
        start = stop
    np.testing.assert_array_equal(e, e1)
    np.testing.assert_array_equal(y, y1)
    assert engine.samples_processed == x.shape[1]


def test_weights_reset_and_kernel_override():
    c = anc.Config.from_dict(small_tables(3, "f64"))
    x, d = signals(3, 3000, np.float64)
    engine = anc.Engine(c)
    assert engine.kernel == "f64" and engine.nodes == 3
    e_first, _ = engine.process(x, d)
    w, h = engine.weights(2)
    assert w.shape == (8,) and h.shape == (4,) and w.dtype == np.float64
    # d ≈ 0.6 x + 0.3 x(n−1) through s = [0.9, −0.3, 0.1]: the controller's
    # response convolved with s approaches [0.6, 0.3, 0, ...].
    assert np.linalg.norm(w) > 0.1
    engine.reset()
    w0, h0 = engine.weights(2)
    assert not w0.any() and not h0.any()
    e_again, _ = engine.process(x, d)
    np.testing.assert_array_equal(e_again, e_first)  # reset is a fresh start
    with pytest.raises(IndexError):
        engine.weights(3)

    q = anc.Engine(c, kernel="q15")
    assert q.kernel == "q15" and q.weight_lsb == 2.0 ** -13  # post_shift 2, the default
    wq, _ = q.weights(0)
    assert wq.dtype == np.int16
    with pytest.raises(ValueError, match="kernel must be one of"):
        anc.Engine(c, kernel="f16")


def test_watchdog_resets_match_process_file(tmp_path):
    c = anc.Config.from_dict(small_tables(2, "f64", mu_fast=40.0, mu_slow=40.0))  # unstable
    x, d = signals(2, 4000, np.float64)
    engine = anc.Engine(c)
    # The weight norm is checked once per block: blocks of audio.block_size, as process_file.
    b = c.block_size
    e = np.concatenate([engine.process(x[:, i:i + b], d[:, i:i + b])[0] for i in range(0, x.shape[1], b)], axis=1)
    assert sum(engine.watchdog_resets) > 0
    assert np.isfinite(e).all()
    write_wav(tmp_path / "in.wav", np.concatenate([x, d]))
    s = anc.process_file(c, tmp_path / "in.wav", tmp_path / "out.wav")
    assert [n["watchdog_resets"] for n in s["node"]] == engine.watchdog_resets
    np.testing.assert_array_equal(read_wav(tmp_path / "out.wav"), e)


def test_q15_config_errors_name_the_key():
    c = anc.Config.from_dict(small_tables(2, "f32", mu_fast=1.5))
    with pytest.raises(ValueError, match="filter.mu_fast"):
        anc.Engine(c, kernel="q15")


@pytest.fixture
def engine():
    return anc.Engine(anc.Config.from_dict(small_tables(3, "f32")))


def test_bad_inputs_raise_and_process_nothing(engine):
    x, d = signals(3, 100, np.float32)

    def rejects(exc, match, *args, **kw):
        with pytest.raises(exc, match=match):
            engine.process(*args, **kw)
        assert engine.samples_processed == 0

    rejects(TypeError, "x must be a numpy array of float32 for kernel f32, got dtype float64", x.astype(np.float64), d)
    rejects(TypeError, "d must be a numpy array of float32", x, d.astype(np.int16))
    rejects(TypeError, "x must be a numpy array of float32 .* got a list", x.tolist(), d)
    rejects(ValueError, r"x must have shape \(nodes, frames\) = \(3, frames\), got \(300,\)", x.ravel(), d)
    rejects(ValueError, r"d must have shape .* got \(2, 100\)", x, d[:2])
    rejects(ValueError, "same number of frames", x, d[:, :50])
    rejects(ValueError, "contiguous frames", x[:, ::2], d[:, ::2])
    rejects(ValueError, "contiguous frames", np.asfortranarray(x), d)
    e, y = np.zeros_like(x), np.zeros_like(x)
    rejects(TypeError, "out must be a tuple", x, d, out=e)
    rejects(TypeError, "out.0. .e. must be a numpy array of float32", x, d, out=(e.astype(np.float64), y))
    rejects(ValueError, r"out arrays must have shape \(3, 100\)", x, d, out=(e[:, :99], y[:, :99]))
    ro = e.copy()
    ro.flags.writeable = False
    rejects(ValueError, "read-only", x, d, out=(ro, y))
    rejects(ValueError, "must not overlap", x, d, out=(e, e))
    rejects(ValueError, "must not overlap", x, d, out=(x, y))
    assert not e.any() and not y.any()
    engine.process(x, d, out=(e, y))  # and the engine still works
    assert engine.samples_processed == 100


@pytest.mark.parametrize("kernel", ["f32", "f64"])
def test_nonfinite_inputs_raise_after_the_block(kernel):
    # The engine's own handling: the sample taken as 0, the node reset (one
    # watchdog reset per block and node), finite outputs; then ValueError
    # naming the first bad sample. Up to that frame the outputs are a clean
    # run's.
    dtype = np.float32 if kernel == "f32" else np.float64
    c = anc.Config.from_dict(small_tables(3, kernel))
    x, d = signals(3, 300, dtype)
    for name, node, frame, value in (("x", 1, 17, np.nan), ("d", 2, 99, -np.inf), ("x", 0, 0, np.inf)):
        bad_x, bad_d = x.copy(), d.copy()
        (bad_x if name == "x" else bad_d)[node, frame] = value
        engine = anc.Engine(c)
        e, y = np.zeros_like(x), np.zeros_like(x)
        kind = "NaN" if np.isnan(value) else "infinite"
        with pytest.raises(ValueError, match=r"%s\[%d, %d\] is %s" % (name, node, frame, kind)):
            engine.process(bad_x, bad_d, out=(e, y))
        assert engine.samples_processed == 300
        assert engine.watchdog_resets == [1 if k == node else 0 for k in range(3)]
        assert np.isfinite(e).all() and np.isfinite(y).all()
        # Before the bad frame the block equals a clean run's.
        clean_e, clean_y = anc.Engine(c).process(x, d)
        np.testing.assert_array_equal(e[:, :frame], clean_e[:, :frame])
        np.testing.assert_array_equal(y[:, :frame], clean_y[:, :frame])
        engine.process(x, d)  # the engine goes on; a clean block raises nothing


def test_gil_is_released_and_threads_equal_serial_runs():
    c = anc.Config.from_dict(small_tables(8, "f64"))
    blocks = [signals(8, 200000, np.float64, seed=s) for s in (11, 12)]
    serial = [anc.Engine(c).process(x, d) for x, d in blocks]

    engines = [anc.Engine(c) for _ in blocks]
    results = [None, None]
    inside = threading.Event()
    stop = threading.Event()

    def work(i):
        x, d = blocks[i]
        results[i] = engines[i].process(x, d)

    # A Python thread that runs while engine 0 is inside process(): it sees
    # the engine busy (weights() raises), which it can only do if process()
    # released the GIL. A process() that held it would keep this thread out
    # until it returned, when the engine is no longer busy.
    def probe():
        while not stop.is_set():
            try:
                engines[0].weights(0)
            except RuntimeError:
                inside.set()
                return

    for attempt in range(20):  # a busy scheduler may run the probe late: retry
        engines[0].reset()
        engines[1].reset()
        stop.clear()
        threads = [threading.Thread(target=work, args=(i,)) for i in (0, 1)]
        p = threading.Thread(target=probe)
        for t in threads:
            t.start()
        p.start()
        for t in threads:
            t.join()
        stop.set()
        p.join()
        for (e, y), (es, ys) in zip(results, serial):
            np.testing.assert_array_equal(e, es)
            np.testing.assert_array_equal(y, ys)
        if inside.is_set():
            break
    assert inside.is_set(), "no Python thread ran while process() was working: the GIL was not released"
