# SPDX-License-Identifier: Apache-2.0
"""The paper's scenarios (SPEC §7) and the coupled room (SPEC §12) as arrays:
anc.scenario.e1(), e3() and e4()."""

from types import SimpleNamespace as _Namespace

from . import _anc


def e3(seed=7, trial=0, frames=20000, floor_record=200000):
    """E3 (ANC): N = 10 nodes on a geometric graph (radius 0.45), P 16 taps and
    S 8 taps common to all nodes, white sources of variance U[0.5, 1.5].

    Returns a namespace with x, d (nodes, frames) float64: trial `trial`'s
    references and primary noise (the signals of `anc experiment e3-learning`
    for that trial); primary, secondary (P, S); variance; graph (positions,
    edges, degree); the per-node Wiener floors d_power, floor_power,
    floor_power_single (from a separate record of floor_record samples) and
    their means; secondary_zeros; and config, the FxDMLMS controller as an
    anc.Config (kernel f64, as the experiment's fxdmlms curve).
    """
    return _Namespace(**_anc._scenario_e3(seed, trial, frames, floor_record))


def e1(seed=7, trial=0, frames=2000):
    """E1 (estimation): N = 20 nodes (radius 0.3), M1 = 5, M2 = 4, Δ = 2.

    Returns a namespace with x, z, d (nodes, frames) float64: trial `trial`'s
    white inputs x_k, the unknown two-rate system's noiseless output z_k and
    d_k = z_k + v_k (the signals of `anc experiment e1-learning` for that
    trial); graph, variance (σ²_k), snr_db, noise_variance, the unknown system
    w_opt, h_opt and output_gain (E[z_k²] = σ²_k · output_gain).
    """
    return _Namespace(**_anc._scenario_e1(seed, trial, frames))


def e4(seed=7):
    """E4 (the coupled room of `anc experiment e4-coupling`): one source and
    N = 8 nodes in a 6 × 4 × 3 m shoebox (beta 0.5, fs 2 kHz), every
    loudspeaker reaching every error microphone.

    Returns a namespace with graph; room_size, beta, sample_rate, source,
    speakers and mics (positions in m); primary (N, taps): p_l from the
    source to mic l; secondary: one (N², taps) array per coupling value, row
    l·N + k the path s_lk from speaker k to mic l (the row order of
    paths.secondary_matrix_file); couplings; d_power and, per coupling,
    floor_power and floor_db (the multichannel Wiener floor).
    """
    return _Namespace(**_anc._scenario_e4(seed))
