#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Faults of the live loop against a JACK dummy server (16 kHz, period 64),
# a few seconds each. Usage: test_live_faults.sh ANC CASE. Each case starts
# its own jackd under a unique name and stops everything it started. The
# model of anc live is the plant's true secondary path behind one JACK period
# (what `anc identify` measures), read from a short plant run's report.
#   server-kill  jackd killed (SIGKILL, SIGTERM) under anc live and anc
#                identify: each exits non-zero within 5 s, says so, and anc
#                live writes its summary ("ok": false).
#   silence      the plant starts after anc live's warm-up (no ANC-off
#                reference: no attenuation figure, a warning), dies mid-run
#                (silent rows do not count; not ok, non-zero), never connects
#                (a 3-node engine against the 4-node plant: non-zero); and a
#                run that ends louder than ANC off (sign-flipped model, no
#                supervisor) is not ok.
#   nodes        a 5-node engine against the 4-node plant on a server with
#                ports for 5: the plant refuses it, naming both counts, and
#                anc live's inputs stay silent (not ok).
#   period-mismatch  a model identified at period 64: anc live on a period-128
#                server, and with frames_per_block = 128 on period 64, stops
#                during the warm-up naming both loops; with
#                --allow-delay-mismatch it warns and runs, and the
#                loudspeaker signal the plant records never exceeds
#                filter.output_limit.
#   limit        forced divergence (sign-flipped model, no supervisor) with
#                filter.output_limit = 1 and 0.25: the plant's recorded
#                loudspeaker peak reaches the limit and never exceeds it.
#   nonfinite    a model tap of 1e308 (a double, no float) is refused at
#                start; a model of 1e30 (the watchdog keeps resetting) and a
#                plant secondary path of 1e30 (non-finite error powers) end
#                not ok, with JSON and CSV that parse (no inf, no NaN).
set -uo pipefail
anc=$1 case=$2
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
cfg=$here/tools/live
work=$(mktemp -d /tmp/anc_live_fault.XXXXXX)
export JACK_NO_AUDIO_RESERVATION=1
fail=0 pids=() jacks=() servers=()
pass() { echo "PASS: $*"; }
failed() { echo "FAIL: $*"; fail=1; }
# A jackd killed with SIGKILL leaves its entry in JACK's shared server
# registry (a handful of slots for every server of the user): a server
# started under the same name takes the entry over and a SIGTERM removes it.
release_server() {
  local name=$1 p
  JACK_DEFAULT_SERVER=$name jackd -n "$name" --no-realtime -d dummy -r 16000 -p 64 >/dev/null 2>&1 </dev/null &
  p=$!
  for _ in $(seq 50); do JACK_DEFAULT_SERVER=$name timeout 2 jack_lsp >/dev/null 2>&1 && break; sleep 0.1; done
  kill -TERM "$p" 2>/dev/null; wait "$p" 2>/dev/null
  rm -f /dev/shm/jack_sem.*_"${name}"_*
}
cleanup() {
  local p s
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  sleep 0.2
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
  for p in "${jacks[@]}"; do kill -TERM "$p" 2>/dev/null; wait "$p" 2>/dev/null; done
  for s in "${servers[@]}"; do release_server "$s"; done
}
trap cleanup EXIT
json() {  # json FILE PYTHON-EXPRESSION-ON-r: exit status of the expression
  /usr/bin/python3 -c "import json,sys; r=json.load(open('$1')); sys.exit(0 if ($2) else 1)" 2>/dev/null
}

# start_jack NAME [PERIOD [jackd options...]]: sets $jack and JACK_DEFAULT_SERVER.
start_jack() {
  local name=$1 period=${2:-64}
  shift 2 2>/dev/null || shift $#
  export JACK_DEFAULT_SERVER="anc_fault_${name}_$$"
  servers+=("$JACK_DEFAULT_SERVER")
  jackd -n "$JACK_DEFAULT_SERVER" --no-realtime "$@" -d dummy -r 16000 -p "$period" ${ports:--C 8 -P 4} \
    >"$work/jackd_$name.log" 2>&1 </dev/null &
  jack=$!
  jacks+=("$jack")
  for _ in $(seq 50); do timeout 2 jack_lsp >/dev/null 2>&1 && return 0; sleep 0.1; done
  echo "FAIL: jackd $name did not start"; cat "$work/jackd_$name.log"; exit 1
}
stop_jack() { kill -TERM "$jack" 2>/dev/null; wait "$jack" 2>/dev/null; }


# start_plant NAME [PLANT.toml]: anc plant in the background, sets $plant.
start_plant() {
  "$anc" plant --config "${2:-$cfg/plant_tonal.toml}" --report "$work/$1_plant.json" \
    >"$work/$1_plant.out" 2>"$work/$1_plant.err" &
  plant=$!
  pids+=("$plant")
}
stop_plant() { kill -TERM "$plant" 2>/dev/null; wait "$plant" 2>/dev/null; }

# model: $work/model.txt, the plant's true secondary paths behind the server's period.
model() {
  "$anc" plant --config "$cfg/plant_tonal.toml" --duration 0.3 --report "$work/model_plant.json" >/dev/null 2>&1 ||
    { echo "FAIL: plant run for the model"; exit 1; }
  /usr/bin/python3 -c "
import json; r = json.load(open('$work/model_plant.json'))
for row in r['secondary']: print(' '.join(['0'] * r['period'] + ['%.17g' % v for v in row]))" >"$work/model.txt"
}

# wait_exit PID SECONDS: waits at most SECONDS for PID; sets $st (124: still running, killed).
wait_exit() {
  local i
  for ((i = 0; i < $2 * 10; ++i)); do
    kill -0 "$1" 2>/dev/null || { wait "$1"; st=$?; return; }
    sleep 0.1
  done
  kill -KILL "$1" 2>/dev/null; wait "$1" 2>/dev/null; st=124
}

# The server dies under a running anc live / anc identify.
server_kill_live() {  # server_kill_live SIGNAL [jackd options]
  local sig=$1 tag=live_$1
  start_jack "$tag" 64 "${@:2}"
  model
  start_plant "$tag"
  "$anc" live --config "$cfg/live.toml" --secondary-model "$work/model.txt" --duration 20 \
    --summary "$work/$tag.json" >"$work/$tag.out" 2>"$work/$tag.err" &
  local live=$!
  pids+=("$live")
  sleep 3
  kill -"$sig" "$jack"
  wait_exit "$live" 5
  stop_plant
  [ "$st" -ne 124 ] && pass "anc live exits within 5 s of jackd's SIG$sig" ||
    { failed "anc live still running 5 s after jackd's SIG$sig"; cat "$work/$tag.err"; }
  [ "$st" -ne 0 ] && [ "$st" -ne 124 ] && pass "anc live exit status $st (non-zero)" || failed "anc live exit status $st"
  grep -q 'JACK server gone' "$work/$tag.err" && pass "anc live says the server is gone" ||
    failed "anc live does not say what happened"
  json "$work/$tag.json" "r['ok'] is False and r['seconds'] > 2" && pass "anc live wrote its summary, \"ok\": false" ||
    failed "anc live summary missing or \"ok\" (SIG$sig)"
}

server_kill_identify() {
  local tag=identify_KILL
  start_jack "$tag"
  start_plant "$tag"
  "$anc" identify --config "$cfg/live.toml" --out "$work/$tag.txt" --seconds 20 >"$work/$tag.out" 2>"$work/$tag.err" &
  local id=$!
  pids+=("$id")
  sleep 3
  kill -KILL "$jack"
  wait_exit "$id" 5
  stop_plant
  [ "$st" -ne 124 ] && pass "anc identify exits within 5 s of jackd's SIGKILL" ||
    { failed "anc identify still running 5 s after jackd's SIGKILL"; cat "$work/$tag.err"; }
  [ "$st" -ne 0 ] && [ "$st" -ne 124 ] && pass "anc identify exit status $st (non-zero)" ||
    failed "anc identify exit status $st"
  grep -q 'JACK server gone.*no model written' "$work/$tag.err" && [ ! -e "$work/$tag.txt" ] &&
    pass "anc identify says the server is gone and writes no model" || failed "anc identify message or model file"
}

# live TAG CONFIG SECONDS [options]: anc live in the background, sets $live.
live() {
  "$anc" live --config "$2" --secondary-model "${model_file:-$work/model.txt}" --duration "$3" \
    --summary "$work/$1.json" --telemetry "$work/$1.csv" "${@:4}" >"$work/$1.out" 2>"$work/$1.err" &
  live=$!
  pids+=("$live")
}
expect() {  # expect "what" FILE PYTHON-EXPRESSION-ON-r
  json "$2" "$3" && pass "$1" || { failed "$1"; cat "${2%.json}.err" "${2%.json}.out" 2>/dev/null; }
}

silence() {
  start_jack silence
  model
  # The plant arrives after the warm-up.
  live late "$cfg/live.toml" 4
  sleep 1.5
  start_plant late
  wait_exit "$live" 15
  stop_plant
  grep -q 'warning: no ANC-off reference for nodes 1 2 3 4' "$work/late.err" && pass "plant late: the warning" ||
    { failed "plant late: no warning"; cat "$work/late.err"; }
  expect "plant late: no attenuation figure (null)" "$work/late.json" \
    "r['attenuation_db'] == [None] * 4 and r['total_attenuation_db'] is None and r['attenuation_xrun_free_db'] in (None, [None] * 4)"
  # The plant dies at 2 s of a 4.5 s run: the last third is silence.
  start_plant dies
  sleep 1.2
  live dies "$cfg/live.toml" 4.5
  sleep 2
  kill -KILL "$plant"; wait "$plant" 2>/dev/null
  wait_exit "$live" 15
  [ "$st" -ne 0 ] && [ "$st" -ne 124 ] && pass "plant dies: anc live exit status $st" ||
    failed "plant dies: anc live exit status $st"
  expect "plant dies: not ok, silent rows left out, no figure from silence" "$work/dies.json" \
    "not r['ok'] and 'silent' in r['stop_reason'] and r['silent_events'] >= 1 and r['tail_seconds_silent'] >= 1 and r['total_attenuation_db'] is None"
  # 3 engine nodes against the 4-node plant: it never connects them.
  sed 's/^nodes = 4/nodes = 3/' "$cfg/live.toml" >"$work/live3.toml"
  head -1 "$work/model.txt" >"$work/model1.txt"
  start_plant three
  sleep 1.2
  model_file=$work/model1.txt live three "$work/live3.toml" 2
  wait_exit "$live" 15
  stop_plant
  [ "$st" -ne 0 ] && [ "$st" -ne 124 ] && pass "3 nodes against 4: anc live exit status $st" ||
    failed "3 nodes against 4: anc live exit status $st"
  expect "3 nodes against 4: not ok, no attenuation figure" "$work/three.json" \
    "not r['ok'] and r['total_attenuation_db'] is None"
  # A sign-flipped model and no supervisor: the loop diverges, the room gets louder.
  sed 's/^\[live\]/[live]\nsupervise = false/' "$cfg/live.toml" >"$work/live_nosup.toml"
  /usr/bin/python3 -c "
import sys
for line in open('$work/model.txt'): print(' '.join(repr(-float(v)) for v in line.split()))" >"$work/model_neg.txt"
  start_plant louder
  sleep 1.2
  model_file=$work/model_neg.txt live louder "$work/live_nosup.toml" 3.5
  wait_exit "$live" 15
  stop_plant
  [ "$st" -ne 0 ] && [ "$st" -ne 124 ] && pass "louder than ANC off: anc live exit status $st" ||
    failed "louder than ANC off: anc live exit status $st"
  expect "louder than ANC off: not ok, the reason" "$work/louder.json" "not r['ok'] and 'louder' in r['stop_reason']"
  stop_jack
}

nodes() {
  ports="-C 10 -P 5" start_jack nodes
  model
  sed 's/^nodes = 4/nodes = 5/' "$cfg/live.toml" >"$work/live5.toml"
  head -1 "$work/model.txt" >"$work/model1.txt"
  start_plant five
  sleep 1.2
  model_file=$work/model1.txt live five "$work/live5.toml" 3
  wait_exit "$live" 15
  stop_plant
  grep -q "client anc_live has 10 inputs and 5 outputs; the plant's 4 nodes (plant.nodes) need 8 and 4: not connected" \
    "$work/five_plant.err" && pass "5 nodes against 4: the plant refuses, naming both counts" ||
    { failed "5 nodes against 4: the plant connected"; cat "$work/five_plant.err"; }
  [ "$st" -ne 0 ] && [ "$st" -ne 124 ] && pass "5 nodes against 4: anc live exit status $st" ||
    failed "5 nodes against 4: anc live exit status $st"
  expect "5 nodes against 4: not ok, no attenuation figure" "$work/five.json" \
    "not r['ok'] and r['total_attenuation_db'] is None"
  stop_jack
}

# peak_within FILE LIMIT: the plant report's loudspeaker peak is at most LIMIT.
peak_within() {
  json "$1" "max(r['y_peak']) <= $2 * (1 + 1e-6) and all(max(e['y_peak']) <= $2 * (1 + 1e-6) for e in r['timeline'])"
}
peak_of() { /usr/bin/python3 -c "import json; print(max(json.load(open('$1'))['y_peak']))"; }

period_mismatch() {
  start_jack p64 64
  start_plant id
  "$anc" identify --config "$cfg/live.toml" --out "$work/id.txt" --seconds 2 >"$work/id.out" 2>"$work/id.err" ||
    { failed "anc identify"; cat "$work/id.err"; }
  grep -q '^# anc identify: rate 16000 Hz, callback 64 frames' "$work/id.txt" &&
    pass "the model records the loop it was measured in" || failed "no loop header in the model"
  sed 's/^\[live\]/[live]\nframes_per_block = 128/' "$cfg/live.toml" >"$work/live_fpb.toml"
  model_file=$work/id.txt live fpb "$work/live_fpb.toml" 4
  wait_exit "$live" 10
  [ "$st" -eq 1 ] && grep -q 'audio loop differs .* 64 frames per callback.* 128 frames per callback' "$work/fpb.err" &&
    pass "frames_per_block 128 against a model of period 64: refused, both figures named" ||
    { failed "frames_per_block 128: status $st"; cat "$work/fpb.err"; }
  stop_plant
  stop_jack
  start_jack p128 128
  start_plant p128
  sleep 1.2
  model_file=$work/id.txt live p128 "$cfg/live.toml" 4
  wait_exit "$live" 10
  [ "$st" -eq 1 ] && grep -q 'audio loop differs .* 64 frames per callback.* 128 frames per callback' "$work/p128.err" &&
    pass "period 128 against a model of period 64: refused, both figures named" ||
    { failed "period 128: status $st"; cat "$work/p128.err"; }
  expect "period 128: stopped in the warm-up (under 1 s)" "$work/p128.json" "not r['ok'] and r['seconds'] < 1.0"
  model_file=$work/id.txt live p128_run "$cfg/live.toml" 4 --allow-delay-mismatch
  wait_exit "$live" 15
  stop_plant
  grep -q 'warning: the audio loop differs .*running anyway' "$work/p128_run.err" &&
    pass "--allow-delay-mismatch: a warning with the figures, and it runs" ||
    { failed "--allow-delay-mismatch: no warning"; cat "$work/p128_run.err"; }
  expect "--allow-delay-mismatch: ran its 4 s" "$work/p128_run.json" "r['seconds'] >= 3.9"
  peak_within "$work/p128_plant.json" 1.0 &&
    pass "period mismatch: the plant's loudspeaker peak $(peak_of "$work/p128_plant.json") <= filter.output_limit 1" ||
    failed "period mismatch: loudspeaker peak $(peak_of "$work/p128_plant.json") beyond 1"
  stop_jack
}

limit() {
  start_jack limit
  model
  /usr/bin/python3 -c "
for line in open('$work/model.txt'): print(' '.join(repr(-float(v)) for v in line.split()))" >"$work/model_neg.txt"
  local lim
  for lim in 1.0 0.25; do
    sed "s/^\[live\]/[live]\nsupervise = false/; s/^\[filter\]/[filter]\noutput_limit = $lim/" "$cfg/live.toml" \
      >"$work/live_$lim.toml"
    start_plant "div_$lim"
    sleep 1.2
    model_file=$work/model_neg.txt live "div_$lim" "$work/live_$lim.toml" 3
    wait_exit "$live" 15
    stop_plant
    local peak
    peak=$(peak_of "$work/div_${lim}_plant.json")
    peak_within "$work/div_${lim}_plant.json" "$lim" && json "$work/div_${lim}_plant.json" "max(r['y_peak']) >= 0.8 * $lim" &&
      pass "forced divergence, output_limit $lim: the plant's loudspeaker peak $peak reaches the limit, never beyond" ||
      failed "forced divergence, output_limit $lim: loudspeaker peak $peak"
    expect "forced divergence, output_limit $lim: the summary names the limit" "$work/div_$lim.json" \
      "r['output_limit'] == $lim"
  done
  stop_jack
}

nonfinite() {
  start_jack nonfinite
  model
  # 1e308 is finite as a double, not as a float: refused before any audio.
  /usr/bin/python3 -c "
rows = [l.split() for l in open('$work/model.txt')]
rows[1][70] = '1e308'
print('\n'.join(' '.join(r) for r in rows))" >"$work/model_e308.txt"
  model_file=$work/model_e308.txt live e308 "$cfg/live.toml" 2
  wait_exit "$live" 10
  [ "$st" -ne 0 ] && [ "$st" -ne 124 ] && grep -q 'model_e308.txt: .*row 2 tap 71 = 1e+308 is beyond the range of a 32-bit float' "$work/e308.err" &&
    pass "a model tap of 1e308 is refused, naming the file, row and tap" ||
    { failed "model tap 1e308: status $st"; cat "$work/e308.err"; }
  # A model of 1e30 with plain LMS: finite as a float, but the weights are not.
  sed 's/^normalized = true/normalized = false/' "$cfg/live.toml" >"$work/live_lms.toml"
  /usr/bin/python3 -c "
for l in open('$work/model.txt'): print(' '.join('1e30' if float(v) else '0' for v in l.split()))" >"$work/model_e30.txt"
  start_plant e30
  sleep 1.2
  model_file=$work/model_e30.txt live e30 "$work/live_lms.toml" 3
  wait_exit "$live" 15
  stop_plant
  [ "$st" -ne 0 ] && [ "$st" -ne 124 ] && pass "a model of 1e30: exit status $st" || failed "a model of 1e30: exit status $st"
  expect "a model of 1e30: not ok, the watchdog named" "$work/e30.json" "not r['ok'] and 'watchdog' in r['stop_reason']"
  # The plant's secondary path of 1e30: error powers beyond a float.
  sed 's/^secondary_delay = 4/secondary_delay = 4\nsecondary = [1e30]/' "$cfg/plant_tonal.toml" >"$work/plant_e30.toml"
  start_plant s30 "$work/plant_e30.toml"
  sleep 1.2
  live s30 "$cfg/live.toml" 4
  wait_exit "$live" 15
  stop_plant
  [ "$st" -ne 0 ] && [ "$st" -ne 124 ] && pass "plant path 1e30: exit status $st" || failed "plant path 1e30: exit status $st"
  expect "plant path 1e30: not ok, the non-finite inputs counted" "$work/s30.json" \
    "not r['ok'] and r['nonfinite_inputs'] > 0"
  local f
  for f in e30 s30; do
    /usr/bin/python3 "$here/tests/json_reports.py" live "$work/$f.json" >/dev/null &&
      pass "$f: live.json parses strictly (no inf, no NaN)" || failed "$f: live.json"
    /usr/bin/python3 "$here/tests/json_reports.py" plant "$work/${f}_plant.json" >/dev/null &&
      pass "$f: plant.json parses strictly" || failed "$f: plant.json"
    ! grep -qiE 'inf|nan' "$work/$f.csv" && [ -s "$work/$f.csv" ] && pass "$f: live.csv without inf or NaN" ||
      failed "$f: live.csv has inf/NaN or is empty"
  done
  stop_jack
}

case $case in
  server-kill)
    server_kill_live KILL
    server_kill_live TERM -S  # synchronous mode, as tools/loopback runs it
    server_kill_identify
    ;;
  silence) silence ;;
  nonfinite) nonfinite ;;
  nodes) nodes ;;
  period-mismatch) period_mismatch ;;
  limit) limit ;;
  *) echo "test_live_faults.sh: unknown case $case" >&2; exit 2 ;;
esac
[ "$fail" -eq 0 ] && rm -rf "$work" || echo "files kept in $work"
exit "$fail"
