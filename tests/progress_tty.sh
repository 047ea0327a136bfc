#!/usr/bin/env bash
# The progress line (issue 16): on a pseudo-terminal, render, converge,
# estimate and figures draw done/total with a rate and erase it at the end;
# through a pipe, or with -q, nothing of it appears. (On the terminal every
# newline comes back as CR LF: a redraw is a CR followed by the line.)
# Usage: progress_tty.sh SLIDELINK_BINARY PTY_RUN CASES_DIR
set -u
export LC_ALL=C
bin=$1; pty=$2; cases=$3
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
pass=0; fail=0
check() { if eval "$2"; then pass=$((pass+1)); else fail=$((fail+1)); echo "FAIL: $1"; sed -n l "$tmp/out" | head -5; fi; }
cr=$(printf '\r'); esc=$(printf '\033')

# name, the line's pattern, command...
on_tty() {
  local name=$1 pat=$2; shift 2
  "$@" 2> "$tmp/out" > /dev/null; rc=$?
  check "$name through a pipe: no progress line" '[ $rc = 0 ] && ! grep -a -q -- "$pat" "$tmp/out" && ! grep -a -q "$esc" "$tmp/out"'
  "$pty" "$tmp/out" "$@" -q; rc=$?
  check "$name -q on a terminal: no progress line" '[ $rc = 0 ] && ! grep -a -q -- "$pat" "$tmp/out" && ! grep -a -q "$esc" "$tmp/out"'
  "$pty" "$tmp/out" "$@"; rc=$?  # last: $tmp/out keeps the terminal's bytes
  check "$name on a terminal: exit 0 (got $rc)" '[ $rc = 0 ]'
  check "$name on a terminal: a progress line '$pat'" 'grep -a -q -- "$pat" "$tmp/out"'
  check "$name on a terminal: redrawn in place (CR) and erased (ESC[K)" 'grep -a -q "$cr$name: " "$tmp/out" && grep -a -q "$esc\[K" "$tmp/out"'
}

on_tty render "render: [0-9]*/21 frames" "$bin" render "$cases/fig04_deploy.json" --set duration=2 --fps 10 --size 160x90 --png-dir "$tmp/frames"
check "render: the last frame's state is drawn, with a rate" 'grep -a -q "render: 21/21 frames  [0-9.]* frames/s" "$tmp/out"'
on_tty converge "converge: [0-9.]*/2 runs" "$bin" converge "$cases/fig11_config1_reverse.json" --elements 2,4 --set solver.method=generalized_alpha --set solver.dt=1e-3
on_tty estimate "estimate: [0-9.]*/4 runs" "$bin" estimate "$cases/fig11_config1_reverse.json"
on_tty figures "figures: [0-9]*/2 tasks" "$bin" figures --only 9 --out "$tmp/fig" --cases "$cases"

echo "progress_tty: $pass passed, $fail failed"
[ $fail = 0 ]
