#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Writes a test recording for `anc process` (docs/tuning.md): one noise
source, a hum (fundamental --hum Hz and four harmonics) plus white broadband
noise, heard by every node's reference microphone (x_k = source) and reaching
node k's error microphone through a pure delay:

    d_k(n) = 0.8 * source(n - delay - k * delay_step) + mic_noise * v_k(n)

with v_k independent white noise. PCM16 WAV, channels x_1..x_N, d_1..d_N.
Standard library only.

    hum_recording.py OUT.wav [--nodes 4] [--rate 48000] [--seconds 4]
                     [--delay 4] [--delay-step 2] [--mic-noise 0.0045]
                     [--broadband 0.08] [--seed 1]
"""
import argparse
import math
import random
import struct
import wave


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--nodes", type=int, default=4)
    ap.add_argument("--rate", type=int, default=48000)
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--hum", type=float, default=120.0)
    ap.add_argument("--delay", type=int, default=4, help="primary delay of node 1, samples")
    ap.add_argument("--delay-step", type=int, default=2, help="extra primary delay per node, samples")
    ap.add_argument("--mic-noise", type=float, default=0.0045, help="RMS of the independent error-mic noise")
    ap.add_argument("--broadband", type=float, default=0.08, help="RMS of the broadband part of the source")
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args()

    rng = random.Random(a.seed)
    frames = int(a.seconds * a.rate)
    amp = [0.2, 0.1, 0.07, 0.05, 0.03]
    src = []
    for n in range(frames):
        v = a.broadband * rng.gauss(0.0, 1.0)
        for h, g in enumerate(amp):
            v += g * math.sin(2 * math.pi * a.hum * (h + 1) * n / a.rate + h)
        src.append(v)
    chans = [src] * a.nodes
    for k in range(a.nodes):
        dk = a.delay + k * a.delay_step
        chans.append([(0.8 * src[n - dk] if n >= dk else 0.0) + a.mic_noise * rng.gauss(0.0, 1.0)
                      for n in range(frames)])

    def pcm(v):
        return max(-32768, min(32767, round(v * 32768.0)))

    with wave.open(a.out, "wb") as w:
        w.setnchannels(len(chans))
        w.setsampwidth(2)
        w.setframerate(a.rate)
        block = 4096
        for t in range(0, frames, block):
            end = min(frames, t + block)
            w.writeframes(b"".join(struct.pack("<" + "h" * len(chans), *(pcm(c[n]) for c in chans))
                                   for n in range(t, end)))


if __name__ == "__main__":
    main()
