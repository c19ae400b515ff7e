# SPDX-License-Identifier: Apache-2.0
"""The offline JSON outputs parse with Python's json module and carry their
fields (json_reports.py lists them): anc process --json on small generated
WAV files (f32 and q15, with and without --anti-noise, a silent recording
whose dB figures are null) and anc demo's summary.json. The live JSON (anc
live, anc plant, the loopback report) is checked in tools/live/test_live.sh.

Usage: test_json_outputs.py ANC_EXE   (ctest: json_outputs). Standard library only.
"""
import os
import random
import struct
import subprocess
import sys
import tempfile
import wave

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import json_reports  # noqa: E402

CONFIG = """[audio]
block_size = 64
[network]
nodes = 2
[filter]
kernel = "{kernel}"
fast_taps = 8
slow_taps = 4
mu_fast = 0.01
mu_slow = 0.01
[paths]
secondary = [0.9, 0.3, -0.1]
"""

failures = []


def expect(cond, what):
    if not cond:
        failures.append(what)
        print(f"FAIL: {what}")


def write_wav(path, channels, frames, silent=False, rate=16000, seed=1):
    """PCM16 x_1, x_2, d_1, d_2: x white at about -14 dBFS, d a short filter of x."""
    rng = random.Random(seed)
    nodes = channels // 2
    x = [[0.0 if silent else rng.gauss(0.0, 0.2) for _ in range(frames)] for _ in range(nodes)]
    d = [[0.7 * xs[t] + (0.4 * xs[t - 1] if t else 0.0) for t in range(frames)] for xs in x]
    cols = x + d
    data = bytearray()
    for t in range(frames):
        for c in cols:
            data += struct.pack("<h", max(-32768, min(32767, round(c[t] * 32767))))
    with wave.open(path, "wb") as w:
        w.setnchannels(channels)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(bytes(data))


def run(args, cwd):
    r = subprocess.run(args, cwd=cwd, capture_output=True, text=True, timeout=300)
    expect(r.returncode == 0, f"{' '.join(args[1:3])}: exit {r.returncode}: {r.stderr.strip()[:300]}")
    return r.returncode == 0


def checked(kind, path, what):
    """The document if it parses and has its fields, else None (and a failure)."""
    try:
        doc, bad = json_reports.check(kind, path)
    except (OSError, ValueError) as e:
        expect(False, f"{what}: {path} does not parse: {e}")
        return None
    for b in bad:
        expect(False, f"{what}: {b}")
    return None if bad else doc


def process_case(tmp, name, kernel, frames, silent=False, anti_noise=True):
    d = os.path.join(tmp, name)
    os.mkdir(d)
    with open(os.path.join(d, "c.toml"), "w") as f:
        f.write(CONFIG.format(kernel=kernel))
    write_wav(os.path.join(d, "in.wav"), 4, frames, silent=silent)
    args = [anc, "process", "--config", "c.toml", "in.wav", "out.wav", "--quiet", "--json", "s.json"]
    if anti_noise:
        args += ["--anti-noise", "y.wav"]
    if not run(args, d):
        return
    s = checked("summary", os.path.join(d, "s.json"), name)
    if s is None:
        return
    expect(s["schema"] == 1, f"{name}: schema {s['schema']}")
    expect(s["kernel"] == kernel, f"{name}: kernel {s['kernel']}")
    expect(s["nodes"] == 2 and len(s["node"]) == 2, f"{name}: nodes {s['nodes']}")
    expect(s["frames"] == frames, f"{name}: frames {s['frames']} for {frames}")
    expect(s["block_size"] == 64, f"{name}: block_size {s['block_size']}")
    expect(s["sample_rate"] == 16000, f"{name}: sample_rate {s['sample_rate']}")
    expect(s["input"] == "in.wav" and s["output"] == "out.wav", f"{name}: input/output {s['input']} {s['output']}")
    expect(s["anti_noise"] == ("y.wav" if anti_noise else None), f"{name}: anti_noise {s['anti_noise']!r}")
    expect([k["node"] for k in s["node"]] == [1, 2], f"{name}: node numbers")
    if silent:
        # 10 log10(0 / 0): undefined, written as null.
        expect(s["attenuation_db"] is None and s["attenuation_tail_db"] is None,
               f"{name}: attenuation of silence {s['attenuation_db']} {s['attenuation_tail_db']}, expected null")
        expect(all(k["attenuation_db"] is None and k["d_power"] == 0 for k in s["node"]),
               f"{name}: per-node attenuation of silence not null")
    else:
        expect(isinstance(s["attenuation_db"], (int, float)) and s["attenuation_db"] < 0,
               f"{name}: attenuation_db {s['attenuation_db']}")
        expect(all(k["d_power"] > 0 and k["e_power"] >= 0 for k in s["node"]), f"{name}: node powers")
    print(f"PASS: {name}: anc process --json ({kernel}, {frames} frames)")


def demo_case(tmp):
    d = os.path.join(tmp, "demo")
    if not run([anc, "demo", "--seconds", "0.5", "--out", d], tmp):
        return
    s = checked("summary", os.path.join(d, "summary.json"), "demo")
    if s is None:
        return
    expect(s["nodes"] == 10 and s["frames"] == 8000, f"demo: nodes {s['nodes']}, frames {s['frames']}")
    expect(s["anti_noise"].endswith("anti_noise.wav"), f"demo: anti_noise {s['anti_noise']}")
    print("PASS: demo: summary.json")


anc = os.path.abspath(sys.argv[1])
with tempfile.TemporaryDirectory(prefix="anc-json-") as tmp:
    process_case(tmp, "f32", "f32", 1000)
    process_case(tmp, "q15", "q15", 777, anti_noise=False)
    process_case(tmp, "silent", "f32", 300, silent=True)
    demo_case(tmp)
print(f"{len(failures)} failure(s)")
sys.exit(1 if failures else 0)
