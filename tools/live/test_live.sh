#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The live tests against a JACK dummy server (4 nodes, 16 kHz,
# period 64). Usage: test_live.sh ANC ANC_RTCHECK. Each part starts its own
# jackd under a unique server name and stops it. Fails (non-zero) on:
#  1. tonal attenuation < 20 dB, white (with primary delay) < 10 dB;
#  2. identified bulk delay off by > 1 sample from plant + JACK period, or a
#     model error >= -20 dB;
#  3. any allocation or lock in the callback (the tonal run uses the rt-check
#     build; a self-test proves the check fails on a violation);
#  4. a NaN from the plant or the plant stopping mid-run ending anc live
#     badly (a non-finite output, no watchdog report, or a status other
#     than 1 with the silent inputs as the reason);
#  5. latency not measured (it is printed for the README);
#  6. a step far too large for the loop (mu = 0.1, 5x the default) not being
#     caught by anc live's divergence supervisor (it must recover, lower the
#     step and still attenuate the tone by 20 dB, judged like 1. on the
#     xrun-free intervals of the last third).
#  7. a JSON report (anc plant's, anc live's, the loopback report's) that
#     does not parse or lacks "schema" or one of its fields (tests/json_reports.py);
#  8. online secondary-path modelling on a plant whose paths change
#     (tools/loopback --path-change, rt-check build): any allocation or lock
#     in the callback, a failed run, or no report.
set -uo pipefail
anc=$1 rtcheck=$2
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
work=$(mktemp -d /tmp/anc_live_test.XXXXXX)
fail=0
check() {  # check "what" python-expression-on-r (r = loopback.json)
  if /usr/bin/python3 -c "import json,sys; r=json.load(open('$3')); sys.exit(0 if ($2) else 1)"; then
    echo "PASS: $1"
  else
    echo "FAIL: $1"; fail=1
  fi
}
json_ok() {  # json_ok KIND FILE...: parses, "schema": 1, exactly the fields of tests/json_reports.py
  if /usr/bin/python3 "$here/tests/json_reports.py" "$@" >/dev/null; then echo "PASS: $1 JSON parses, schema 1, its fields"
  else echo "FAIL: $1 JSON (${*:2})"; fail=1; fi
}

echo "== 1-3, 5: tonal loopback, rt-check build"
if timeout 150 "$here/tools/loopback" --duration 12 --noise tonal --anc "$rtcheck" --out "$work/tonal" \
    --server "anc_test_tonal_$$" 2>"$work/tonal.err"; then
  grep 'rt-check' "$work/tonal.err" "$work/tonal/live.err"
  check "tonal attenuation >= 20 dB" "r['total_attenuation_db'] <= -20 and max(r['attenuation_db']) <= -20" "$work/tonal/loopback.json"
  check "identified delay within 1 sample" "all(abs(d - r['expected_delay']) <= 1 for d in r['identified_delay'])" "$work/tonal/loopback.json"
  check "model error < -20 dB" "max(r['model_error_db']) < -20" "$work/tonal/loopback.json"
  check "latency measured" "len(r['latency_samples']) == r['nodes']" "$work/tonal/loopback.json"
  json_ok plant "$work/tonal/plant.json"; json_ok live "$work/tonal/live.json"; json_ok loopback "$work/tonal/loopback.json"
  if grep -q 'rt-check: [1-9][0-9]* callbacks checked: 0 allocations, 0 frees, 0 lock operations' "$work/tonal/live.err"; then
    echo "PASS: no allocation or lock in the live callback"; else echo "FAIL: rt-check"; fail=1; fi
else
  echo "FAIL: tonal loopback run"; cat "$work/tonal.err"; fail=1
fi

echo "== 1: white loopback (primary delay 96 samples)"
if timeout 150 "$here/tools/loopback" --duration 15 --noise white --anc "$anc" --out "$work/white" \
    --server "anc_test_white_$$" 2>"$work/white.err"; then
  check "white attenuation >= 10 dB" "r['total_attenuation_db'] <= -10 and max(r['attenuation_db']) <= -10" "$work/white/loopback.json"
  json_ok plant "$work/white/plant.json"; json_ok live "$work/white/live.json"; json_ok loopback "$work/white/loopback.json"
else
  echo "FAIL: white loopback run"; cat "$work/white.err"; fail=1
fi

echo "== 8: path change, online modelling (rt-check build)"
if timeout 200 "$here/tools/loopback" --path-change --duration 12 --anc "$rtcheck" --out "$work/change" \
    --server "anc_test_change_$$" 2>"$work/change.err"; then
  n=$(grep -hc 'rt-check: [1-9][0-9]* callbacks checked: 0 allocations, 0 frees, 0 lock operations' "$work/change.err")
  [ "$n" -ge 2 ] && echo "PASS: no allocation or lock in the callback, fixed and online model ($n runs checked)" ||
    { echo "FAIL: rt-check of the path-change runs"; grep 'rt-check' "$work/change.err"; fail=1; }
  [ -f "$work/change/path_change.json" ] && echo "PASS: path-change report written" ||
    { echo "FAIL: no path_change.json"; fail=1; }
  json_ok plant "$work/change/plant_fixed.json" "$work/change/plant_online.json"
  json_ok live "$work/change/live_fixed.json" "$work/change/live_online.json"
  grep 'path change, model' "$work/change.err" || true
else
  echo "FAIL: path-change loopback run"; cat "$work/change.err"; fail=1
fi

echo "== 3: the rt-check fails on a violation (self-test)"
export JACK_NO_AUDIO_RESERVATION=1 JACK_DEFAULT_SERVER="anc_test_rob_$$"
timeout 60 jackd -n "$JACK_DEFAULT_SERVER" --no-realtime -d dummy -r 16000 -p 64 -C 8 -P 4 >"$work/jackd.log" 2>&1 &
jack=$!
for _ in $(seq 50); do timeout 2 jack_lsp >/dev/null 2>&1 && break; sleep 0.1; done
ANC_RTCHECK_SELFTEST=1 timeout 20 "$rtcheck" live --config "$here/tools/live/live.toml" \
  --secondary-model "$work/tonal/secondary.txt" --duration 1 >/dev/null 2>"$work/selftest.err"
st=$?
if [ "$st" -eq 70 ] && grep -q 'rt-check: FAILED' "$work/selftest.err"; then echo "PASS: rt-check self-test detects an allocation"
else echo "FAIL: rt-check self-test (status $st)"; cat "$work/selftest.err"; fail=1; fi

echo "== 6: divergence supervisor: mu = 0.1 must be caught, lowered and still attenuate"
# Its files take the names loopback_report.py reads, so the attenuation is
# judged as in part 1: the plant's own e and d over the xrun-free intervals
# of the last third (an xrun is a sandbox scheduling glitch; one 0.5 s
# interval hit by one reads about -13 dB and can pull anc live's own
# last-third figure, printed above the report, under 20 dB).
mu=$work/mu; mkdir -p "$mu"; cp "$work/tonal/secondary.txt" "$mu/secondary.txt"
sed 's/^mu_fast = .*/mu_fast = 0.1/; s/^mu_slow = .*/mu_slow = 0.1/' "$here/tools/live/live.toml" >"$mu/live_mu.toml"
"$anc" plant --config "$here/tools/live/plant_tonal.toml" --report "$mu/plant.json" >"$mu/plant.out" 2>&1 &
plant=$!
sleep 1.2  # the plant connects engines after its ANC-off second: anc live's warm-up then hears the noise
timeout 40 "$anc" live --config "$mu/live_mu.toml" --secondary-model "$mu/secondary.txt" \
  --duration 11 --summary "$mu/live.json" >"$mu/live.out" 2>"$mu/live.err"
st=$?
kill -TERM "$plant" 2>/dev/null; wait "$plant" 2>/dev/null
grep -E 'diverged|ANC on again|ANC stays off' "$mu/live.err"; cat "$mu/live.out"
[ "$st" -eq 0 ] && echo "PASS: anc live with mu = 0.1 exits cleanly (0)" || { echo "FAIL: anc live (mu = 0.1) exit status $st"; fail=1; }
check "the supervisor recovered and lowered the step" "r['recoveries'] >= 1 and not r['supervisor_gave_up'] and r['mu_fast'] < 0.1" "$mu/live.json"
json_ok live "$mu/live.json"
if [ ! -f "$mu/plant.json" ]; then
  echo "FAIL: no plant report for the divergence run"; cat "$mu/plant.out"; fail=1
elif /usr/bin/python3 "$here/tools/live/loopback_report.py" "$mu" >"$mu/report.out" 2>&1; then
  grep -E 'attenuation|including' "$mu/report.out"
  check "tonal attenuation >= 20 dB after the recovery (over >= 1 xrun-free s)" \
    "r['xrun_free_seconds'] >= 1.0 and r['total_attenuation_db'] <= -20 and max(r['attenuation_db']) <= -20" "$mu/loopback.json"
  json_ok plant "$mu/plant.json"; json_ok loopback "$mu/loopback.json"
else
  echo "FAIL: loopback_report.py failed on the divergence run"; cat "$mu/report.out"; fail=1
fi

# Asynchronous server here: a killed client does not stall the graph, so
# anc live sees its inputs go silent and must carry on (in synchronous mode
# the stall ends it with "the audio stream stalled" and status 1).
echo "== 4: robustness: NaN from the plant at 3 s, plant killed at 6 s"
sed 's/anc_off_seconds = 1.0/anc_off_seconds = 1.0\nnan_at_seconds = 3.0/' "$here/tools/live/plant_tonal.toml" >"$work/plant_nan.toml"
"$anc" plant --config "$work/plant_nan.toml" --report "$work/plant_nan.json" >"$work/plant_nan.out" 2>&1 &
plant=$!
timeout 40 "$anc" live --config "$here/tools/live/live.toml" --secondary-model "$work/tonal/secondary.txt" \
  --duration 9 --summary "$work/rob.json" >"$work/rob.out" 2>"$work/rob.err" &
live=$!
sleep 6.5
kill -KILL "$plant" 2>/dev/null; wait "$plant" 2>/dev/null
wait "$live"; st=$?
cat "$work/rob.err" | grep -v ' s att dB' ; cat "$work/rob.out"
# Inputs that went silent make the run not ok: status 1, the reason given.
[ "$st" -eq 1 ] && grep -q 'inputs went silent' "$work/rob.err" && echo "PASS: anc live exits 1: the inputs went silent" ||
  { echo "FAIL: anc live exit status $st (1 and 'inputs went silent' expected)"; fail=1; }
check "outputs stayed finite" "r['nonfinite_outputs'] == 0" "$work/rob.json"
check "the watchdog reported the NaN" "r['watchdog_resets'] >= 1 and r['divergence_records'] >= 1" "$work/rob.json"
check "the lost plant was reported" "r['silent_events'] >= 1" "$work/rob.json"
json_ok live "$work/rob.json"
kill -TERM "$jack" 2>/dev/null; wait "$jack" 2>/dev/null

for f in tonal white; do [ -f "$work/$f/loopback.json" ] && /usr/bin/python3 "$here/tools/live/loopback_report.py" "$work/$f"; done
[ "$fail" -eq 0 ] && rm -rf "$work" || echo "files kept in $work"
exit "$fail"
