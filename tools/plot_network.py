#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""Learning curves of networked nodes on E3: lockstep, latest over lossy late
links (drop = 0.3, delay = 4, paced nodes) and the non-cooperative network.

Usage: /usr/bin/python3 tools/plot_network.py ANC OUT.png [BASE_PORT]

Runs `ANC cluster` and `ANC process` on E3 (N = 10, geometric 0.45,
M1 = 16, M2 = 8, Δ = 2, μ1 = 0.04, f64, combine_every 16, 20 000 frames;
the setting of test_cluster) and draws the residual 10 log10 Σe²/Σd² over
windows of 500 frames, all nodes together (d from a run with μ = 0), with
Debian's python3-matplotlib. The PNG is written under a temporary name and
renamed.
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


def path(rng, taps, decay):
    p = rng.standard_normal(taps) * np.exp(-decay * np.arange(taps))
    return "[" + ", ".join(repr(float(v)) for v in p / np.sqrt(np.sum(p * p))) + "]"


def e3_config(port, combination, mu, extra=""):
    rng = np.random.default_rng(3)
    return (f"[audio]\nblock_size = 64\n[rates]\ndecimation = 2\n[network]\nnodes = 10\n"
            f"topology = \"geometric\"\nradius = 0.45\nseed = 1\ncombination = \"{combination}\"\n"
            f"combine_every = 16\n[filter]\nkernel = \"f64\"\nlayout = \"reference\"\nfast_taps = 16\n"
            f"slow_taps = 8\noutput_limit = 1000\nmu_fast = {mu}\nmu_slow = 0.005\n[paths]\nprimary = {path(rng, 16, 0.2)}\n"
            f"secondary = {path(rng, 8, 0.3)}\n[transport]\nkind = \"zeromq\"\nbase_port = {port}\n"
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
        x = np.vstack([0.5 * math.sqrt(rng.uniform(0.5, 1.5)) * rng.standard_normal(frames) for _ in range(10)])
        write_wav(j("e3.wav"), x)
        cfgs = {"lockstep": e3_config(port, "metropolis", 0.04),
                "latest": e3_config(port, "metropolis", 0.04, LATE + "pace = 1\n"),
                "none": e3_config(port, "none", 0.04), "d": e3_config(port, "metropolis", 0.0)}
        for name, text in cfgs.items():
            open(j(name + ".toml"), "w").write(text)
        run("cluster", "--config", j("lockstep.toml"), j("e3.wav"), j("lockstep.wav"))
        run("cluster", "--config", j("latest.toml"), j("e3.wav"), j("latest.wav"))
        run("process", "--config", j("none.toml"), j("e3.wav"), j("none.wav"))
        cfg0 = cfgs["d"].replace("mu_slow = 0.005", "mu_slow = 0.0")
        open(j("d.toml"), "w").write(cfg0)
        run("process", "--config", j("d.toml"), j("e3.wav"), j("d.wav"))
        dpow = read_wav(j("d.wav")) ** 2
        win = 500

        def curve(name):
            e = read_wav(j(name + ".wav")) ** 2
            nw = frames // win
            return [10 * math.log10(e[:, i * win:(i + 1) * win].sum() / dpow[:, i * win:(i + 1) * win].sum())
                    for i in range(nw)]

        e3 = {n: curve(n) for n in ("lockstep", "latest", "none")}

    fig, ax0 = plt.subplots(figsize=(7, 4.2))
    ax = [ax0]
    t = [(i + 0.5) * win / 16000 for i in range(len(e3["lockstep"]))]
    ax[0].plot(t, e3["lockstep"], label="lockstep (= one process)")
    ax[0].plot(t, e3["latest"], label="latest, drop 0.3, delay 4, paced")
    ax[0].plot(t, e3["none"], label="non-cooperative")
    ax[0].set_xlabel("time [s]")
    ax[0].set_ylabel("residual Σe²/Σd² [dB]")
    ax[0].set_title("E3 (N = 10), μ1 = 0.04, combine_every 16")
    ax[0].grid(True, alpha=0.3)
    ax[0].legend()
    fig.tight_layout()
    tmp_png = out + ".tmp.png"
    fig.savefig(tmp_png, dpi=110)
    os.replace(tmp_png, out)
    print("E3 last window: " + ", ".join(f"{k} {v[-1]:.2f} dB" for k, v in e3.items()))


if __name__ == "__main__":
    main()
