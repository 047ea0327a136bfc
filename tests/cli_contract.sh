#!/usr/bin/env bash
# Command-line contract: exit statuses, the CSV header, no partial files.
# Usage: cli_contract.sh SLIDELINK_BINARY CASES_DIR
set -u
export LC_ALL=C
bin=$1; cases=$2
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
check() { if eval "$2"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL: $1"; fi; }

"$bin" run "$cases/fig04_deploy.json" --csv "$tmp/ok.csv" -q; rc=$?
check "run exits 0" '[ $rc = 0 ]'
check "CSV header starts with t,free_length,tip_deflection" 'head -n1 "$tmp/ok.csv" | grep -q "^t,free_length,tip_deflection"'
check "801 data rows for 4 s at 0.005 s" '[ $(($(wc -l < "$tmp/ok.csv") - 1)) = 801 ]'
check "first row is t=0 with the initial deflection" 'sed -n 2p "$tmp/ok.csv" | grep -q "^0,1.8,-5.0*e-03"'
check "no NaN in the CSV" '! grep -qi nan "$tmp/ok.csv"'
check "the inverse dynamics columns follow (issue 14)" 'head -n1 "$tmp/ok.csv" | grep -q ",torque1,torque2,slide_force,energy,joint_work$"'
check "no temporary left behind" '[ -z "$(ls -A "$tmp" | grep tmp)" ]'

expect2() {  # name, json text, expected key in the message
  key=$3
  printf '%s' "$2" > "$tmp/case.json"
  "$bin" run "$tmp/case.json" --csv "$tmp/bad.csv" -q 2> "$tmp/err"; rc=$?
  check "$1: exit 2 (got $rc)" '[ $rc = 2 ]'
  check "$1: message names $3" 'grep -q -- "$key" "$tmp/err"'
  check "$1: no CSV written" '[ ! -e "$tmp/bad.csv" ]'
}
base=$(cat "$cases/fig04_deploy.json")
expect2 "malformed JSON" '{ "beam": ' "malformed JSON"
expect2 "unknown key" "$(echo "$base" | sed 's/"EI"/"EJ"/')" "beam.EJ"
expect2 "wrong type" "$(echo "$base" | sed 's/"elements": 4/"elements": "four"/')" "beam.elements"
expect2 "negative length" "$(echo "$base" | sed 's/"length": 3.6/"length": -3.6/')" "beam.length"
expect2 "zero elements" "$(echo "$base" | sed 's/"elements": 4/"elements": 0/')" "beam.elements"
expect2 "a number beyond a double" "$(echo "$base" | sed 's/"EI": 756.65/"EI": 1e999/')" "beam.EI: 1e999 is beyond a double (line [0-9]*, column [0-9]*)"
expect2 "output rows beyond the limit" "$(echo "$base" | sed 's/"interval": 0.005/"interval": 1e-9/')" "output.interval"
expect2 "an integer beyond range" "$(echo "$base" | sed 's/"elements": 4/"elements": 1e308/')" "beam.elements"
expect2 "tip deflection beyond small deflection" "$(echo "$base" | sed 's/"tip_deflection": -0.005/"tip_deflection": 0.5/')" "initial.tip_deflection"
expect2 "a beam too stiff to integrate" "$(echo "$base" | sed 's/"EI": 756.65/"EI": 1e308/')" "beam.EI"
expect2 "free length leaves (0, L_t)" "$(echo "$base" | sed 's/"rate": 0.3/"rate": 0.5/')" "joints.slide"

"$bin" run "$tmp/missing.json" --csv "$tmp/bad.csv" -q 2>/dev/null; rc=$?
check "unreadable file exits 2" '[ $rc = 2 ] && [ ! -e "$tmp/bad.csv" ]'
"$bin" run "$cases/fig04_deploy.json" --csv "$tmp/bad.csv" --set beam.elemnts=8 -q 2>"$tmp/err"; rc=$?
check "--set with a typo exits 2 naming the key" '[ $rc = 2 ] && grep -q beam.elemnts "$tmp/err" && [ ! -e "$tmp/bad.csv" ]'
"$bin" run "$cases/fig04_deploy.json" --csv "$tmp/c.csv" --set formulation=consistent --set beam.elements=8 -q; rc=$?
check "--set formulation=consistent beam.elements=8 runs" '[ $rc = 0 ] && [ -s "$tmp/c.csv" ]'
"$bin" run "$cases/fig04_deploy.json" --csv "$tmp/e.csv" --error-estimate -q 2>"$tmp/err"; rc=$?
check "--error-estimate reports time and discretisation error" '[ $rc = 0 ] && grep -q "time integration" "$tmp/err" && grep -q discretisation "$tmp/err"'
"$bin" --bogus-option >/dev/null 2>&1; rc=$?
check "bad command line exits 2" '[ $rc = 2 ]'
"$bin" --help > "$tmp/help"; rc=$?
check "--help lists the commands" '[ $rc = 0 ] && grep -q run "$tmp/help" && grep -q info "$tmp/help"'
"$bin" info "$cases/fig05_retract.json" > "$tmp/info"; rc=$?
check "info prints frequencies and crossings" '[ $rc = 0 ] && grep -q frequencies "$tmp/info" && grep -q "node crossings" "$tmp/info"'

"$bin" run "$cases/fig04_deploy.json" --csv "$tmp/s.csv" --set formulation=consistent --set beam.discretisation=spectral -q; rc=$?
check "spectral run writes the same CSV header and rows" '[ $rc = 0 ] && head -n1 "$tmp/s.csv" | grep -q "^t,free_length,tip_deflection" && [ $(($(wc -l < "$tmp/s.csv") - 1)) = 801 ]'
check "spectral run writes its joint forces (no NaN)" '! grep -qi nan "$tmp/s.csv"'
"$bin" run "$cases/fig04_deploy.json" --csv "$tmp/bad.csv" --set beam.discretisation=spectral -q 2>"$tmp/err"; rc=$?
check "spectral with the paper formulation exits 2 naming the key" '[ $rc = 2 ] && grep -q beam.discretisation "$tmp/err" && [ ! -e "$tmp/bad.csv" ]'
"$bin" converge "$cases/fig04_deploy.json" --reference bogus --csv "$tmp/bad.csv" 2>"$tmp/err" >/dev/null; rc=$?
check "converge --reference bogus exits 2" '[ $rc = 2 ] && grep -q -- --reference "$tmp/err" && [ ! -e "$tmp/bad.csv" ]'

# The render stack is opened only by the drawing commands (issue 13).
heavy='OSMesa|LLVM|avcodec|avformat|swscale|x264'
LD_DEBUG=files "$bin" run "$cases/fig04_deploy.json" --csv "$tmp/l.csv" -q 2> "$tmp/libs"; rc=$?
check "a CSV run maps none of OSMesa, LLVM, libav*, x264" '[ $rc = 0 ] && grep -q "calling init" "$tmp/libs" && ! grep "calling init" "$tmp/libs" | grep -qE "$heavy"'
LD_DEBUG=files "$bin" --help > /dev/null 2> "$tmp/libs"; rc=$?
check "--help maps none of them" '[ $rc = 0 ] && ! grep "calling init" "$tmp/libs" | grep -qE "$heavy"'
if "$bin" --help | grep -q contact-sheet; then
  LD_DEBUG=files "$bin" plot "$cases/fig04_deploy.json" --png "$tmp/p.png" 2> "$tmp/libs"; rc=$?
  check "plot opens the render module and writes its PNG" '[ $rc = 0 ] && [ -s "$tmp/p.png" ] && grep "calling init" "$tmp/libs" | grep -q slidelink_draw'
  # libx264 is loaded by the MP4 writer alone, and libav* by nothing (issue 19, docs/log/rendering-passes.md "Third pass").
  LD_DEBUG=files "$bin" render "$cases/fig04_deploy.json" --set duration=0.1 --png-dir "$tmp/pngs" -q 2> "$tmp/libs"; rc=$?
  check "render to PNG frames maps OSMesa but none of libav*, x264" '[ $rc = 0 ] && [ -s "$tmp/pngs/frame_000003.png" ] && grep "calling init" "$tmp/libs" | grep -q OSMesa && ! grep "calling init" "$tmp/libs" | grep -qE "avcodec|avformat|x264"'
  LD_DEBUG=files "$bin" render "$cases/fig04_deploy.json" --set duration=0.1 --mp4 "$tmp/m.mp4" -q 2> "$tmp/libs"; rc=$?
  check "render to MP4 loads libx264, none of libav*, and writes the file" '[ $rc = 0 ] && [ -s "$tmp/m.mp4" ] && grep "calling init" "$tmp/libs" | grep -q libx264 && ! grep "calling init" "$tmp/libs" | grep -qE "avcodec|avformat|avutil"'
  "$bin" plot "$cases/fig07_deploy_rotate.json" --y torque2 --png "$tmp/t2.png"; rc=$?
  check "plot --y torque2 writes its PNG" '[ $rc = 0 ] && [ -s "$tmp/t2.png" ]'
  "$bin" plot "$cases/fig07_deploy_rotate.json" --y torque9 --png "$tmp/t9.png" 2> "$tmp/err"; rc=$?
  check "plot --y with an unknown quantity: exit 2, named, no PNG" '[ $rc = 2 ] && grep -q torque9 "$tmp/err" && [ ! -e "$tmp/t9.png" ]'
fi

# Interrupted work leaves nothing half-written and earlier outputs untouched (issue 13).
echo earlier > "$tmp/keep.csv"
"$bin" run "$cases/fig04_deploy.json" --set formulation=consistent --set beam.elements=256 --set solver.rtol=1e-10 \
  --csv "$tmp/keep.csv" -q & pid=$!
# A background job starts with SIGINT ignored: signal only once the tool has
# its handler (bit 2 of SigCgt), or a slow start-up (ASan, a busy machine) loses it.
for _ in $(seq 300); do
  cgt=$(awk '/^SigCgt/ {print $2}' /proc/$pid/status 2>/dev/null) || break
  [ -n "$cgt" ] && (( 0x$cgt & 2 )) && break
  sleep 0.02
done
sleep 0.2; kill -INT $pid; wait $pid; rc=$?
check "SIGINT during a run exits 130, the earlier CSV untouched (got $rc)" '[ $rc = 130 ] && [ "$(cat "$tmp/keep.csv")" = earlier ] && [ -z "$(ls -A "$tmp" | grep part)" ]'
if "$bin" --help | grep -q contact-sheet; then
  "$bin" render "$cases/stress/free_vibration_1000s.json" --set duration=10000 --fps 240 --mp4 "$tmp/big.mp4" -q 2>"$tmp/err"; rc=$?
  check "a render of more than 1e6 frames is refused at once naming duration" '[ $rc = 2 ] && grep -q duration "$tmp/err" && [ ! -e "$tmp/big.mp4" ]'
  echo earlier > "$tmp/keep.mp4"
  "$bin" render "$cases/fig07_deploy_rotate.json" --mp4 "$tmp/keep.mp4" --fps 240 -q & pid=$!
  for _ in $(seq 100); do ls -A "$tmp" | grep -q 'keep.mp4.part' && break; sleep 0.1; done
  kill -TERM $pid; wait $pid; rc=$?
  check "SIGTERM during a render exits 143, removes its temporary, the earlier MP4 untouched (got $rc)" '[ $rc = 143 ] && [ "$(cat "$tmp/keep.mp4")" = earlier ] && [ -z "$(ls -A "$tmp" | grep part)" ]'
fi

echo "$pass passed, $fail failed"
[ $fail = 0 ]
