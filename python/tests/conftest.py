# SPDX-License-Identifier: Apache-2.0
"""Shared helpers of the Python tests: the anc binary, small configurations,
and a WAV reader/writer written from the RIFF format (independent of
libsndfile, which the engine side uses)."""

import os
import struct
import subprocess

import numpy as np
import pytest

import anc

# WAV format tags: 1 = PCM, 3 = IEEE float.
_FORMATS = {np.dtype(np.int16): (1, 16), np.dtype(np.float32): (3, 32), np.dtype(np.float64): (3, 64)}


def write_wav(path, planar, rate=16000):
    """Writes (channels, frames) samples: int16 as PCM16, float32/float64 as IEEE float."""
    tag, bits = _FORMATS[planar.dtype]
    channels, frames = planar.shape
    data = np.ascontiguousarray(planar.T).astype(planar.dtype.newbyteorder("<")).tobytes()
    block = channels * bits // 8
    fmt = struct.pack("<HHIIHH", tag, channels, rate, rate * block, block, bits)
    chunks = b"fmt " + struct.pack("<I", len(fmt)) + fmt
    if tag == 3:  # non-PCM formats carry a fact chunk
        chunks += b"fact" + struct.pack("<II", 4, frames)
    chunks += b"data" + struct.pack("<I", len(data)) + data
    with open(path, "wb") as f:
        f.write(b"RIFF" + struct.pack("<I", 4 + len(chunks)) + b"WAVE" + chunks)


def read_wav(path):
    """Reads a PCM16 or IEEE-float WAV (also WAVE_FORMAT_EXTENSIBLE) as (channels, frames)."""
    with open(path, "rb") as f:
        raw = f.read()
    assert raw[:4] == b"RIFF" and raw[8:12] == b"WAVE", path
    pos, fmt, data = 12, None, None
    while pos + 8 <= len(raw):
        cid, size = raw[pos:pos + 4], struct.unpack("<I", raw[pos + 4:pos + 8])[0]
        body = raw[pos + 8:pos + 8 + size]
        if cid == b"fmt ":
            fmt = struct.unpack("<HHIIHH", body[:16])
            if fmt[0] == 0xFFFE:  # extensible: the sub-format GUID starts with the tag
                fmt = (struct.unpack("<H", body[24:26])[0],) + fmt[1:]
        elif cid == b"data":
            data = body
        pos += 8 + size + (size & 1)
    tag, channels, _, _, _, bits = fmt
    dtype = {(1, 16): "<i2", (3, 32): "<f4", (3, 64): "<f8"}[(tag, bits)]
    return np.frombuffer(data, dtype=dtype).reshape(-1, channels).T.copy()


@pytest.fixture(scope="session")
def anc_exe():
    exe = os.environ.get("ANC_EXE")
    if not exe:
        pytest.skip("ANC_EXE (the anc binary) not set; ctest sets it")
    return exe


def run_anc(exe, *args):
    """Runs the anc binary; returns its CompletedProcess (stdout, stderr as text)."""
    return subprocess.run([exe, *map(str, args)], capture_output=True, text=True, check=False)


def small_tables(nodes=4, kernel="f32", **filter_keys):
    """A ring of `nodes` nodes with a 3-tap secondary path (TOML tables as dicts)."""
    f = {"kernel": kernel, "fast_taps": 8, "slow_taps": 4, "mu_fast": 0.01, "mu_slow": 0.01}
    f.update(filter_keys)
    return {
        "network": {"nodes": nodes, "topology": "ring"},
        "filter": f,
        "paths": {"secondary": [0.9, -0.3, 0.1]},
    }


def signals(nodes, frames, dtype, seed=1):
    """References x and primary noise d = a short FIR of x plus noise, (nodes, frames)."""
    rng = np.random.default_rng(seed)
    x = 0.25 * rng.standard_normal((nodes, frames))
    d = 0.6 * x + 0.3 * np.roll(x, 1, axis=1) + 0.01 * rng.standard_normal((nodes, frames))
    d[:, 0] = 0.6 * x[:, 0]
    if np.dtype(dtype) == np.int16:
        return (np.round(x * 32767).astype(np.int16), np.round(d * 32767).astype(np.int16))
    return x.astype(dtype), d.astype(dtype)


DTYPES = {"f32": np.float32, "f64": np.float64, "q15": np.int16}


@pytest.fixture
def config():
    return anc.Config.from_dict(small_tables())
