# SPDX-License-Identifier: Apache-2.0
"""Active noise control over acoustic sensor networks: diffusion multi-rate
LMS (FxDMLMS) engines, their configuration, the simulator and the paper's
experiments, on NumPy arrays.

The work is done by the C++ library (the extension anc._anc); this package
only re-exports it and turns its JSON summaries into dicts. See
docs/python.md.

    >>> import anc
    >>> sc = anc.scenario.e3(seed=7, frames=4000)
    >>> engine = anc.Engine(sc.config, kernel="f32")
    >>> e, y = engine.process(sc.x.astype("float32"), sc.d.astype("float32"))
"""

import json as _json

from . import _anc
from . import scenario
from ._anc import Config, ConfigError, Engine, wiener_floor

__all__ = ["Config", "ConfigError", "Engine", "EXPERIMENTS", "process_file", "wiener_floor", "experiment", "scenario"]


def process_file(config, input, output, anti_noise=None, format="same", progress=None):
    """Runs `anc process --config C input output [--anti-noise Y] [--format F]`:
    reads x_1..x_N, d_1..d_N (or x only with paths.primary) from the sound file
    `input`, writes the residual e_1..e_N to `output` (and y to `anti_noise`),
    and returns the summary of `anc process --json` as a dict. The output files
    appear only when everything succeeded. `progress(done, total)` is called
    about ten times a second; Ctrl-C (or an exception in it) stops the run and
    removes the partial output. Bad files raise RuntimeError, a bad config
    ValueError; both name the file, key or channel.
    """
    text = _anc._process_file(config, str(input), str(output), "" if anti_noise is None else str(anti_noise),
                              format, progress)
    return _json.loads(text)


#: The experiments of `anc experiment NAME` (anc.experiment's names).
EXPERIMENTS = tuple(_anc._experiment_names())


def experiment(name, trials=100, seed=7, threads=0, iterations=None, error_snr=None, progress=None):
    """Runs the experiment `name` of `anc experiment` (one of EXPERIMENTS:
    e1-topology, e1-stepsize, e1-learning, e3-topology, e3-learning,
    e3-stepsize, e4-coupling, path-change) and returns
    {"curves": {name: numpy array}, "summary": {...}}:
    the trial-averaged curves in linear units (the CLI's CSV has them in dB,
    10·log10), and the scenario, steady states and labels. Results do not
    depend on `threads` (0 = all cores). `iterations` (None: E1 2000, E3
    20000) is the CLI's --iterations; `error_snr` (E3 only: None, a number or
    (lo, hi) in dB) its --error-snr; `progress(done, total)` is called after
    each trial.

    e4-coupling (the coupled room, `iterations` default 40000) gives
    attenuation_db_<controller> against curves["coupling"] (in dB, as the
    CLI's e4_coupling.csv), the multichannel Wiener floor and the learning
    curves at the last coupling value. path-change (fixed length: 10 s at
    8 kHz, the change at 5 s) gives the per-window residuals of the fixed
    and the online model, the model error and the auxiliary-noise RMS, and
    the figures of merit in the summary.

    e3-stepsize is one sweep: the search for FxDMLMS's largest converging
    step, then every curve on the step grid up to it; `anc experiment
    e3-stepsize` runs it with error_snr=None and again with error_snr=20.
    """
    return _anc._experiment(name, trials, seed, threads, iterations or 0, error_snr, progress)
