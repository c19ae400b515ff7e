#!/usr/bin/python3
# SPDX-License-Identifier: Apache-2.0
"""The cost of calling the engine from Python: anc.Engine.process on blocks of
B frames with preallocated out= arrays, against the C++ engine alone on the
same blocks (a C++ loop over Engine::process, Engine._time_blocks), in one
run. E3 (N = 10, M1 = 16, M2 = 8, Δ = 2), kernel f32 by default.

    PYTHONPATH=build/python python3 python/benchmarks/overhead.py [--frames 16384] [--repeats 200]

Prints a Markdown table: per block size the best of `repeats` passes of each
over the record, in ns per frame (all N nodes), and the overhead in per cent:
the median over the passes of the ratio of a Python pass to the C++ pass run
right before or after it (alternating), which cancels the load and clock
changes that slow both alike.
"""

import argparse
import statistics
import time

import numpy as np

import anc


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=1 << 14)
    p.add_argument("--repeats", type=int, default=200)
    p.add_argument("--blocks", default="64,256,4096")
    p.add_argument("--kernel", default="f32", choices=["f32", "f64"])
    a = p.parse_args()

    sc = anc.scenario.e3(seed=7, frames=a.frames, floor_record=1000)
    dtype = np.float32 if a.kernel == "f32" else np.float64
    x, d = sc.x.astype(dtype), sc.d.astype(dtype)
    e, y = np.empty_like(x), np.empty_like(x)
    engine = anc.Engine(sc.config, kernel=a.kernel)
    print(f"E3: {engine.nodes} nodes, kernel {engine.kernel} ({engine.kernel_name}), {a.frames} frames, "
          f"best of {a.repeats}\n")
    print("| block [frames] | C++ engine [ns/frame] | anc.Engine.process [ns/frame] | overhead |")
    print("|---:|---:|---:|---:|")
    for b in map(int, a.blocks.split(",")):
        frames = a.frames - a.frames % b
        blocks = [(x[:, i:i + b], d[:, i:i + b], (e[:, i:i + b], y[:, i:i + b])) for i in range(0, frames, b)]
        process = engine.process

        def python_pass():
            t0 = time.perf_counter()
            for xb, db, out in blocks:
                process(xb, db, out)
            return time.perf_counter() - t0

        def cpp_pass():
            return engine._time_blocks(x[:, :frames], d[:, :frames], e[:, :frames], y[:, :frames], b)

        cpp, py, ratio = [], [], []
        for r in range(a.repeats):
            # Back to back, in alternating order: the ratio of a pair cancels
            # the load and clock changes that move both alike.
            if r % 2:
                q, c = python_pass(), cpp_pass()
            else:
                c, q = cpp_pass(), python_pass()
            cpp.append(c)
            py.append(q)
            ratio.append(q / c)
        c, q = min(cpp) / frames * 1e9, min(py) / frames * 1e9
        print(f"| {b} | {c:.1f} | {q:.1f} | {100 * (statistics.median(ratio) - 1):+.1f} % |")

if __name__ == "__main__":
    main()
