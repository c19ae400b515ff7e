#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Learning curves of networked nodes on E3: lockstep, latest over lossy late
links (drop = 0.3, delay = 4, paced nodes) and the non-cooperative network.

Usage: /usr/bin/python3 tools/plot_network.py ANC OUT.png [BASE_PORT]

Runs `ANC cluster` and `ANC process` on E3 (N = 10, geometric 0.45,
M1 = 16, M2 = 8, Δ = 2, μ1 = μ2 = 0.04, sources of variance U[0.5, 1.5],
f64, combine_every 16, blocks of 64, 20 000 frames: the setting of
test_cluster, with the P, S, graph and source variances of `anc
experiment`'s E3 scenario at seed 7, the noise drawn by numpy) and draws the
residual 10 log10 Σe²/Σd² over windows of 500 frames, all nodes together
(d from a run with μ = 0), with Debian's python3-matplotlib. The PNG is
written under a temporary name and renamed.
"""
import math
import os
import struct
import subprocess
import sys
import tempfile

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def write_wav(path, planar, rate=16000):
    ch, n = planar.shape
    data = planar.T.astype("<f8").tobytes()
    fmt = struct.pack("<HHIIHH", 3, ch, rate, rate * ch * 8, ch * 8, 64)
    with open(path, "wb") as f:
        f.write(b"RIFF" + struct.pack("<I", 4 + 8 + len(fmt) + 8 + len(data)) + b"WAVE")
        f.write(b"fmt " + struct.pack("<I", len(fmt)) + fmt)
        f.write(b"data" + struct.pack("<I", len(data)) + data)


def read_wav(path):
    b = open(path, "rb").read()
    i, fmt = 12, None
    while i < len(b):
        cid, sz = b[i:i + 4], struct.unpack("<I", b[i + 4:i + 8])[0]
        if cid == b"fmt ":
            fmt = struct.unpack("<HHIIHH", b[i + 8:i + 24])
        if cid == b"data":
            data = b[i + 8:i + 8 + sz]
            break
        i += 8 + sz + (sz & 1)
    ch, bits = fmt[1], fmt[5]
    dt = {64: "<f8", 32: "<f4", 16: "<i2"}[bits]
    v = np.frombuffer(data, dtype=dt).astype(float)
    if bits == 16:
        v /= 32768.0
    return v.reshape(-1, ch).T


# The E3 scenario of `anc experiment` at seed 7 (anc::make_anc_scenario),
# to 6 decimals: P, S (common to all nodes) and σ²_k.
E3_P = [-0.763937, 0.468493, 0.047201, -0.2469, -0.086575, 0.247154, 0.123596, 0.083872, -0.060388, 0.142394,
        -0.051756, -0.053206, 0.068383, 0.076046, 0.041668, 0.034759]
E3_S = [-0.88728, -0.33017, -0.001711, 0.252735, -0.113038, 0.145991, -0.074794, 0.012586]
E3_VAR = [0.622443, 0.554, 0.959429, 0.793821, 0.60862, 0.867944, 1.439706, 0.772373, 1.003788, 0.885689]


def taps(v):
    return "[" + ", ".join(repr(float(t)) for t in v) + "]"


def e3_config(port, combination, mu, extra=""):
    return (f"[audio]\nblock_size = 64\n[rates]\ndecimation = 2\n[network]\nnodes = 10\n"
            f"topology = \"geometric\"\nradius = 0.45\nseed = 7\ncombination = \"{combination}\"\n"
            f"combine_every = 16\n[filter]\nkernel = \"f64\"\nlayout = \"reference\"\nfast_taps = 16\n"
            f"slow_taps = 8\noutput_limit = 1000\nmu_fast = {mu}\nmu_slow = {mu}\n[paths]\nprimary = {taps(E3_P)}\n"
            f"secondary = {taps(E3_S)}\n[transport]\nkind = \"zeromq\"\nbase_port = {port}\n"
            f"timeout_ms = 2000\n{extra}")


LATE = "sync = \"latest\"\nmax_staleness = 8\ndrop = 0.3\ndelay = 4\n"


def main():
    anc, out = sys.argv[1], sys.argv[2]
    port = int(sys.argv[3]) if len(sys.argv) > 3 else 27000
    with tempfile.TemporaryDirectory() as tmp:
        j = lambda name: os.path.join(tmp, name)  # noqa: E731
        run = lambda *a: subprocess.run([anc, *a, "--quiet"], check=True)  # noqa: E731
        rng = np.random.default_rng(7)
        frames = 20000
        x = np.vstack([math.sqrt(v) * rng.standard_normal(frames) for v in E3_VAR])
        write_wav(j("e3.wav"), x)
        cfgs = {"lockstep": e3_config(port, "metropolis", 0.04),
                "latest": e3_config(port, "metropolis", 0.04, LATE + "pace = 1\n"),
                "none": e3_config(port, "none", 0.04), "d": e3_config(port, "metropolis", 0.0)}
        for name, text in cfgs.items():
            open(j(name + ".toml"), "w").write(text)
        run("cluster", "--config", j("lockstep.toml"), j("e3.wav"), j("lockstep.wav"))
        run("cluster", "--config", j("latest.toml"), j("e3.wav"), j("latest.wav"))
        run("process", "--config", j("none.toml"), j("e3.wav"), j("none.wav"))
        run("process", "--config", j("d.toml"), j("e3.wav"), j("d.wav"))
        dpow = read_wav(j("d.wav")) ** 2
        win = 500

        def curve(name):
            e = read_wav(j(name + ".wav")) ** 2
            nw = frames // win
            return [10 * math.log10(e[:, i * win:(i + 1) * win].sum() / dpow[:, i * win:(i + 1) * win].sum())
                    for i in range(nw)]

        e3 = {n: curve(n) for n in ("lockstep", "latest", "none")}
        tail = {n: 10 * math.log10((read_wav(j(n + ".wav"))[:, -frames // 10:] ** 2).sum() /
                                   dpow[:, -frames // 10:].sum()) for n in e3}

    fig, ax0 = plt.subplots(figsize=(7, 4.2))
    ax = [ax0]
    t = [(i + 0.5) * win / 16000 for i in range(len(e3["lockstep"]))]
    ax[0].plot(t, e3["lockstep"], label="lockstep (= one process)")
    ax[0].plot(t, e3["latest"], label="latest, drop 0.3, delay 4, paced")
    ax[0].plot(t, e3["none"], label="non-cooperative")
    ax[0].set_xlabel("time [s]")
    ax[0].set_ylabel("residual Σe²/Σd² [dB]")
    ax[0].set_title("E3 (N = 10), μ1 = μ2 = 0.04, combine_every 16")
    ax[0].grid(True, alpha=0.3)
    ax[0].legend()
    fig.tight_layout()
    tmp_png = out + ".tmp.png"
    fig.savefig(tmp_png, dpi=110)
    os.replace(tmp_png, out)
    print("E3, the last 10 %: " + ", ".join(f"{k} {v:.2f} dB" for k, v in tail.items()))


if __name__ == "__main__":
    main()
