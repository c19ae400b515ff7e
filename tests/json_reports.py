# SPDX-License-Identifier: Apache-2.0
"""The fields of every JSON document the tools write, and a checker.

Each document parses with Python's json module, has "schema": 1 and exactly
the fields listed here (no more, no fewer), each of the listed type:
  summary   anc process --json, anc demo's summary.json (io/src/offline.cpp)
  live      anc live --summary (tools/anc/live.cpp)
  plant     anc plant --report (tools/anc/plant.cpp)
  loopback  tools/live/loopback_report.py's loopback.json
A number that is undefined (e.g. the dB of silence) is null, never Inf/NaN
(json.load would accept those; the checker does not).

Usage: json_reports.py KIND FILE...   exit status 1 on the first bad file.
Standard library only.
"""
import json
import math
import sys

SCHEMA = 1


class Opt:
    """A field that may be null."""

    def __init__(self, spec):
        self.spec = spec


NUM = "num"  # int or float, finite
NUM_OR_NULL = Opt(NUM)

SUMMARY_NODE = {
    "node": "int", "d_power": NUM_OR_NULL, "e_power": NUM_OR_NULL, "attenuation_db": NUM_OR_NULL,
    "d_power_tail": NUM_OR_NULL, "e_power_tail": NUM_OR_NULL, "attenuation_tail_db": NUM_OR_NULL,
    "watchdog_resets": "int", "clipped_e": "int", "clipped_y": "int", "clipped_in": "int", "saturated": "int",
    "limited": "int",
}

SUMMARY_FLOORS = {
    "first_frame": "int", "frames": "int", "elapsed_s": NUM_OR_NULL, "own_db": NUM_OR_NULL, "common_db": NUM_OR_NULL,
    "node": [{"node": "int", "own_db": NUM_OR_NULL, "common_db": NUM_OR_NULL}], "warning": Opt("str"),
}

KINDS = {
    "summary": {
        "schema": "int", "version": "str", "input": "str", "output": "str", "anti_noise": Opt("str"), "kernel": "str",
        "output_format": "str", "nodes": "int", "block_size": "int", "sample_rate": NUM_OR_NULL,
        "frames": "int", "tail_frames": "int", "elapsed_s": NUM_OR_NULL, "realtime_factor": NUM_OR_NULL,
        "attenuation_db": NUM_OR_NULL, "attenuation_tail_db": NUM_OR_NULL, "watchdog_resets": "int",
        "clipped": "int", "clipped_input": "int", "saturated": "int", "output_limit": NUM_OR_NULL, "limited": "int",
        "node": [SUMMARY_NODE], "floors": Opt(SUMMARY_FLOORS),
    },
    "live": {
        "schema": "int", "version": "str", "ok": "bool", "stop_reason": "str", "seconds": NUM_OR_NULL,
        "sample_rate": NUM_OR_NULL, "nodes": "int",
        "period": "int", "period_us": NUM_OR_NULL, "attenuation_db": [NUM_OR_NULL],
        "total_attenuation_db": NUM_OR_NULL, "tail_seconds_all": NUM_OR_NULL,
        "attenuation_xrun_free_db": Opt([NUM_OR_NULL]), "total_attenuation_xrun_free_db": NUM_OR_NULL,
        "tail_seconds_xrun_free": NUM_OR_NULL, "tail_seconds_silent": NUM_OR_NULL,
        "callback_us": {"p50": NUM_OR_NULL, "p99": NUM_OR_NULL, "max": NUM_OR_NULL, "count": "int"},
        "xruns": "int", "watchdog_resets": "int", "nonfinite_outputs": "int", "nonfinite_inputs": "int",
        "output_limit": NUM_OR_NULL, "limited_outputs": "int", "silent_events": "int",
        "divergence_records": "int", "recoveries": "int", "supervisor_gave_up": "bool",
        "mu_fast": NUM_OR_NULL, "mu_slow": NUM_OR_NULL, "loop_delay": "int",
    },
    "plant": {
        "schema": "int", "version": "str", "ok": "bool", "stop_reason": "str", "sample_rate": NUM_OR_NULL, "period": "int",
        "nodes": "int", "source": "str", "level": NUM_OR_NULL, "primary_delay": "int", "secondary_delay": "int",
        "secondary_bulk_delay": "int", "secondary": [[NUM_OR_NULL]], "coupled": "bool",
        "secondary_matrix": Opt([[NUM_OR_NULL]]),
        "change_at": NUM_OR_NULL, "secondary_after": [[NUM_OR_NULL]],
        "anc_off": {"seconds": NUM_OR_NULL, "d_power_db": [NUM_OR_NULL]},
        "xruns": "int", "nan_blocks": "int", "nonfinite_y": "int", "y_peak": [NUM_OR_NULL],
        "timeline": [{
            "t": NUM_OR_NULL, "client": "str", "xruns": "int", "attenuation_db": [NUM_OR_NULL],
            "total_db": NUM_OR_NULL, "d_db": [NUM_OR_NULL], "e_db": [NUM_OR_NULL], "y_db": [NUM_OR_NULL],
            "y_peak": [NUM_OR_NULL],
        }],
    },
    "loopback": {
        "schema": "int", "source": "str", "sample_rate": NUM, "period": "int", "nodes": "int",
        "coupled": "bool", "identified_delay": ["int"], "expected_delay": "int", "model_error_db": [NUM],
        "matrix_model_error_db": NUM_OR_NULL, "cross_model_error_db": NUM_OR_NULL,
        "latency_samples": ["int"], "attenuation_db": [NUM], "total_attenuation_db": NUM,
        "median_interval_total_db": NUM, "attenuation_with_xruns_db": [NUM], "total_with_xruns_db": NUM,
        "tail_seconds": NUM, "tail_seconds_with_xruns": NUM, "xrun_free_seconds": NUM,
        "callback_us": {"p50": NUM_OR_NULL, "p99": NUM_OR_NULL, "max": NUM_OR_NULL, "count": "int"},
        "period_us": NUM_OR_NULL, "live_xruns": "int", "plant_xruns": "int", "watchdog_resets": "int",
        "recoveries": "int", "mu_end": [NUM_OR_NULL], "nonfinite_outputs": "int", "live_ok": "bool",
        "plant_ok": "bool",
    },
}

# Arrays with one entry per node (top-level fields of the kind).
PER_NODE = {
    "summary": ["node"],
    "live": ["attenuation_db"],
    "plant": ["secondary"],
    "loopback": ["identified_delay", "model_error_db", "latency_samples", "attenuation_db"],
}


def problems(value, spec, where):
    """The ways `value` differs from `spec` (empty: it matches)."""
    if isinstance(spec, Opt):
        return [] if value is None else problems(value, spec.spec, where)
    if isinstance(spec, dict):
        if not isinstance(value, dict):
            return [f"{where}: an object expected, got {value!r:.60}"]
        out = [f"{where}.{k}: missing" for k in spec if k not in value]
        out += [f"{where}.{k}: not a field of this document" for k in value if k not in spec]
        for k in spec:
            if k in value:
                out += problems(value[k], spec[k], f"{where}.{k}")
        return out
    if isinstance(spec, list):
        if not isinstance(value, list):
            return [f"{where}: an array expected, got {value!r:.60}"]
        return [p for i, v in enumerate(value) for p in problems(v, spec[0], f"{where}[{i}]")]
    ok = {
        "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
        "num": lambda v: isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v),
        "str": lambda v: isinstance(v, str),
        "bool": lambda v: isinstance(v, bool),
    }[spec](value)
    return [] if ok else [f"{where}: {spec} expected, got {value!r:.60}"]


def _no_constant(name):
    raise ValueError(f"{name} is not JSON (a non-finite number must be null)")


def check(kind, path):
    """Parses `path` and returns (document, problems)."""
    with open(path, encoding="utf-8") as f:
        doc = json.load(f, parse_constant=_no_constant)
    out = problems(doc, KINDS[kind], kind)
    if isinstance(doc, dict):
        if doc.get("schema") != SCHEMA:
            out.append(f'{kind}.schema: {doc.get("schema")!r}, expected {SCHEMA}')
        n = doc.get("nodes")
        for key in PER_NODE[kind]:
            if isinstance(doc.get(key), list) and len(doc[key]) != n:
                out.append(f"{kind}.{key}: {len(doc[key])} entries for {n} nodes")
    return doc, out


def main(argv):
    if len(argv) < 3 or argv[1] not in KINDS:
        print(f"usage: {argv[0]} {'|'.join(KINDS)} FILE...", file=sys.stderr)
        return 2
    for path in argv[2:]:
        try:
            _, bad = check(argv[1], path)
        except (OSError, ValueError) as e:
            bad = [f"does not parse: {e}"]
        if bad:
            print(f"{path} ({argv[1]}):\n  " + "\n  ".join(bad[:20]), file=sys.stderr)
            return 1
        print(f"{path}: {argv[1]} JSON, schema {SCHEMA}, fields as listed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
