#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The coupled room on a JACK dummy server (16 kHz, period 64):
# tools/loopback --coupled runs anc plant with plant_coupled.toml (4 nodes,
# image-source room, coupling 1, one shared reference), anc identify of the
# 4 x 4 matrix and anc live with adfxlms (live_coupled.toml), all from the
# rt-check build. Usage: test_live_coupled.sh ANC_RTCHECK. Fails (non-zero) on:
#  1. tonal attenuation < 15 dB, in total or at any node (the plant's own e
#     and d over the xrun-free intervals of the last third);
#  2. an identified matrix with a model error >= -20 dB against the plant's
#     (each mic's row of N paths, and the whole matrix), or an own path's
#     bulk delay off by > 1 sample from the plant's plus one JACK period;
#  3. any allocation or lock in anc live's or anc identify's callback;
#  4. a JSON report that does not parse or lacks one of its fields.
set -uo pipefail
rtcheck=$1
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
work=$(mktemp -d /tmp/anc_live_coupled.XXXXXX)
fail=0
check() {  # check "what" python-expression-on-r FILE
  if /usr/bin/python3 -c "import json,sys; r=json.load(open('$3')); sys.exit(0 if ($2) else 1)"; then
    echo "PASS: $1"
  else
    echo "FAIL: $1"; fail=1
  fi
}
json_ok() {
  if /usr/bin/python3 "$here/tests/json_reports.py" "$@" >/dev/null; then echo "PASS: $1 JSON parses, schema 1, its fields"
  else echo "FAIL: $1 JSON (${*:2})"; fail=1; fi
}

r=$work/c/loopback.json
run() { timeout 200 "$here/tools/loopback" --coupled --duration 20 --anc "$rtcheck" --out "$work/c" \
    --server "anc_test_coupled_$$_$1" 2>"$work/c.err"; }
# On a loaded host the synchronous JACK dummy server can stop calling a
# client for good (anc identify then stops: "the audio stream stalled", no
# model written; jackd logs an 80 ms timeout every cycle), seen in about one
# run in three at a load average of 10-12; the
# matrix identifier's callback (about 0.2 ms per period) meets it more often
# than the decoupled one. Such a run is shown and repeated once.
ok=0
if run 1; then ok=1
elif grep -q 'anc identify: the audio stream stalled' "$work/c.err"; then
  echo "NOTE: the JACK server stalled during anc identify (first run, below); repeating once"
  grep -h 'stalled' "$work/c.err"
  rm -rf "$work/c"
  run 2 && ok=1
fi
if [ "$ok" -eq 1 ]; then
  check "coupled room: tonal attenuation >= 15 dB (total and every node)" \
    "r['coupled'] and r['total_attenuation_db'] <= -15 and max(r['attenuation_db']) <= -15" "$r"
  check "identified matrix: model error < -20 dB per mic and over all N² paths" \
    "max(r['model_error_db']) < -20 and r['matrix_model_error_db'] < -20" "$r"
  check "identified own-path delay within 1 sample" \
    "all(abs(d - r['expected_delay']) <= 1 for d in r['identified_delay'])" "$r"
  # anc identify's stderr is the loopback's, anc live's its own file.
  n=$(grep -c 'rt-check: [1-9][0-9]* callbacks checked: 0 allocations, 0 frees, 0 lock operations' \
      "$work/c.err" "$work/c/live.err" | awk -F: '{s += $NF} END {print s}')
  if [ "$n" -ge 2 ]; then echo "PASS: no allocation or lock in the identify and live callbacks"
  else echo "FAIL: rt-check ($n clean reports, 2 expected)"; grep -h 'rt-check' "$work/c.err" "$work/c/live.err"; fail=1; fi
  json_ok plant "$work/c/plant.json"; json_ok live "$work/c/live.json"; json_ok loopback "$r"
  /usr/bin/python3 "$here/tools/live/loopback_report.py" "$work/c"
else
  echo "FAIL: coupled loopback run"; cat "$work/c.err"; fail=1
fi
[ "$fail" -eq 0 ] && rm -rf "$work" || echo "files kept in $work"
exit "$fail"
