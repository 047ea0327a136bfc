#!/usr/bin/env bash
# slidelink sweep end to end (issue 17, docs/sweep.md). Usage:
#   sweep_test.sh MODE SLIDELINK SPEC     MODE: local | resume | parallel | slurm
# local:    the 3 x 4 grid with 2 workers; each trace is `slidelink run`'s CSV of
#           its case.json; a rerun runs nothing; sweep-collect gives the same
#           summary; a bad axis value fails before any run with the key named;
#           plot-sweep draws a PNG.
# resume:   SIGTERM midway (workers killed, no half-written file), the same
#           command again: the summary of an uninterrupted sweep, no run done twice;
#           a worker killed mid-run: its run is "crashed", a rerun redoes only it.
# guard:    what is refused (issue 33): --emit into a folder whose driver holds
#           sweep.lock (nothing replaced), "axes": [] and --chunk-size 0 (the key
#           named); plot-sweep with 10 groups and failed runs (marked, each group
#           its own colour: test_sweep_plot).
# parallel: the grid through GNU parallel (--emit parallel) and sweep-collect.
# slurm:    the grid as a Slurm array job on a single-node cluster started here
#           (munged, slurmctld, slurmd on localhost, as root), sbatch --wait.
# parallel and slurm compare their summary.csv with the local one's, timings
# (cpu_s) left out. Without GNU parallel or Slurm (or root, for slurmd) they
# skip (77), unless SLIDELINK_REQUIRE_CLUSTER is set (CI), when that fails.
set -u
mode=$1 exe=$2 spec=$3
here=$(cd "$(dirname "$0")" && pwd)
work=$(mktemp -d /tmp/slidelink_sweep_${mode}_XXXXXX)
cleanup_extra=:
trap 'eval "$cleanup_extra"; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
skip() {
  if [ -n "${SLIDELINK_REQUIRE_CLUSTER:-}" ]; then fail "$* (SLIDELINK_REQUIRE_CLUSTER is set; tools/test.sh installs it)"; fi
  echo "SKIP: $*"; exit 77
}
# summary.csv without its timing column (cpu_s, the last).
untimed() { awk -F, 'NR == 1 && $NF != "cpu_s" { print "no cpu_s column" > "/dev/stderr"; exit 1 } { NF--; print }' OFS=, "$1"; }
rows() { awk -F, -v s="$2" 'NR > 1 && $0 ~ s' "$1" | wc -l; }
# Processes whose command line contains $1 (no procps needed; builtins only,
# so that the scan is quick beside runs of 0.1 s).
pids_matching() {
  local p a
  for p in /proc/[0-9]*; do
    mapfile -d '' a < "$p/cmdline" 2>/dev/null || continue
    case "${a[*]}" in *"$1"*) echo "${p#/proc/}" ;; esac
  done
}

# The reference: the grid on this machine.
local_sweep() {
  "$exe" sweep "$spec" --out "$work/local" --jobs 2 -q; local rc=$?
  [ $rc = 0 ] || fail "local sweep exited $rc"
  [ "$(rows "$work/local/summary.csv" ',ok,')" = 12 ] || { cat "$work/local/summary.csv"; fail "local: expected 12 ok runs"; }
}

# Each run ended once, and its trace and result are complete files.
check_outputs() {
  local d=$1
  [ -z "$(find "$d" -name '.*part*')" ] || fail "$d: temporaries left: $(find "$d" -name '.*part*')"
  local ends; ends=$(grep -c '^end ' "$d/sweep.log")
  [ "$ends" = 12 ] || fail "$d: $ends runs ended, expected 12 (sweep.log: $(cat "$d/sweep.log"))"
  [ "$(awk '$1 == "end" { print $2 }' "$d/sweep.log" | sort | uniq -d)" = "" ] || fail "$d: a run was done twice"
}

compare() {  # summary of $1 against the local one, timings left out
  diff <(untimed "$work/local/summary.csv") <(untimed "$1/summary.csv") || fail "$1/summary.csv differs from the local sweep's"
  for f in "$work"/local/runs/*/trace.csv; do
    cmp -s "$f" "$1/runs/$(basename "$(dirname "$f")")/trace.csv" || fail "$1: trace of $(basename "$(dirname "$f")") differs"
  done
}

case $mode in
local)
  local_sweep
  check_outputs "$work/local"
  [ "$(head -1 "$work/local/summary.csv")" = "index,run,joints.slide.rate,beam.end_mass,status,exit_code,cause,t_end_s,peak_abs_tip_m,rms_tip_m,motion_end_s,residual_amp_m,peak_abs_exit_moment_Nm,peak_abs_torque1_Nm,peak_abs_torque2_Nm,peak_abs_slide_force_N,steps,rejected,cpu_s" ] \
    || fail "summary header: $(head -1 "$work/local/summary.csv")"
  # Row 6 is rate 0.2, end mass 2 (last axis fastest).
  awk -F, 'NR == 8 && !($3 == 0.2 && $4 == 2) { exit 1 }' "$work/local/summary.csv" || fail "row order: $(sed -n 8p "$work/local/summary.csv")"
  # Every trace is what `slidelink run` writes for the run's case.json.
  for d in "$work"/local/runs/*/; do
    "$exe" run "$d/case.json" --csv "$work/run.csv" -q || fail "run $d/case.json"
    cmp -s "$work/run.csv" "$d/trace.csv" || fail "$d/trace.csv is not slidelink run's CSV of its case"
  done
  # The peak |tip| of the summary is the trace's.
  id=$(awk -F, 'NR == 2 { print $2 }' "$work/local/summary.csv")
  peak=$(awk -F, 'NR > 1 { v = $3 < 0 ? -$3 : $3; if (v > m) m = v } END { printf "%.9e", m }' "$work/local/runs/$id/trace.csv")
  awk -F, -v p="$peak" 'NR == 2 { d = $9 - p; if (d < 0) d = -d; exit !(d <= 1e-9 * p) }' "$work/local/summary.csv" \
    || fail "peak_abs_tip_m $(awk -F, 'NR == 2 { print $9 }' "$work/local/summary.csv") against the trace's $peak"
  # The motion never ends (constant rates): no residual amplitude.
  [ "$(awk -F, 'NR > 1 && $12 != "" ' "$work/local/summary.csv" | wc -l)" = 0 ] || fail "residual amplitude of a motion that never ends"
  # A rerun finds every run complete and runs nothing.
  cp "$work/local/summary.csv" "$work/first.csv"
  "$exe" sweep "$spec" --out "$work/local" --jobs 2 2> "$work/rerun.txt" || fail "rerun: $(cat "$work/rerun.txt")"
  grep -q "12 runs (0 now, 12 done before)" "$work/rerun.txt" || fail "rerun ran something: $(cat "$work/rerun.txt")"
  check_outputs "$work/local"
  cmp -s "$work/first.csv" "$work/local/summary.csv" || fail "rerun changed summary.csv"
  "$exe" sweep-collect "$work/local" -q || fail "sweep-collect"
  cmp -s "$work/first.csv" "$work/local/summary.csv" || fail "sweep-collect's summary differs from sweep's"
  # A run removed is reported missing (exit 4), then redone alone.
  rm "$work/local/runs/$id/result.json"
  "$exe" sweep-collect "$work/local" 2> "$work/collect.txt"; rc=$?
  [ $rc = 4 ] && grep -q "run 0 (joints.slide.rate=0.1, beam.end_mass=0): missing" "$work/collect.txt" \
    || fail "sweep-collect with a run missing: exit $rc, $(cat "$work/collect.txt")"
  "$exe" sweep "$spec" --out "$work/local" -q || fail "sweep after a removed result"
  [ "$(grep -c "^end $id" "$work/local/sweep.log")" = 2 ] || fail "the removed run was not redone once"
  diff <(untimed "$work/first.csv") <(untimed "$work/local/summary.csv") || fail "the redone run's row differs"
  # A bad axis value: exit 2 before any run, the key and value named, nothing written.
  specdir=$(cd "$(dirname "$spec")" && pwd)
  sed -e 's/"values": \[0.1, 0.2, 0.3\]/"values": [0.1, 0.2, 0.6]/' -e "s|\"base\": \"|\"base\": \"$specdir/|" "$spec" > "$work/bad.json"
  "$exe" sweep "$work/bad.json" --out "$work/bad" 2> "$work/bad.txt"; rc=$?
  [ $rc = 2 ] || fail "bad axis value: exit $rc"
  grep -q "run 8 of 12 (joints.slide.rate=0.6, beam.end_mass=0): joints.slide" "$work/bad.txt" || fail "bad axis value: $(cat "$work/bad.txt")"
  [ ! -e "$work/bad" ] || fail "bad axis value: $work/bad written"
  "$exe" sweep "$spec" --out "$work/bad" --set beam.elemnts=8 2> "$work/bad.txt"; rc=$?
  [ $rc = 2 ] && grep -q "beam.elemnts" "$work/bad.txt" && [ ! -e "$work/bad" ] || fail "--set typo: exit $rc, $(cat "$work/bad.txt")"
  # plot-sweep: peak deflection against the speed, one line per end mass.
  if "$exe" --help | grep -q plot-sweep; then
    "$exe" plot-sweep "$work/local" --x joints.slide.rate --y peak_abs_tip_m --group beam.end_mass --png "$work/plot.png" || fail "plot-sweep"
    [ "$(head -c 8 "$work/plot.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "plot-sweep wrote no PNG"
    "$exe" plot-sweep "$work/local" --x joints.slide.rate --y peak_abs_tip_m --png "$work/p2.png" 2> "$work/p2.txt"; rc=$?
    [ $rc = 2 ] && grep -q "axis beam.end_mass has 4 values" "$work/p2.txt" && [ ! -e "$work/p2.png" ] || fail "plot-sweep without --group: $rc $(cat "$work/p2.txt")"
    "$exe" plot-sweep "$work/local" --x joints.slide.rate --y peak_abs_tip_m --where beam.end_mass=2 --png "$work/p3.png" || fail "plot-sweep --where"
  fi
  ;;
resume)
  # Runs long enough to stop midway: 16 elements.
  "$exe" sweep "$spec" --out "$work/ref" --jobs 2 -q --set beam.elements=16 || fail "reference sweep"
  "$exe" sweep "$spec" --out "$work/r" --jobs 2 -q --set beam.elements=16 & pid=$!
  for _ in $(seq 1 2000); do
    [ "$(ls "$work"/r/runs/*/result.json 2>/dev/null | wc -l)" -ge 3 ] && break
    sleep 0.005
  done
  "$exe" sweep "$spec" --out "$work/r" --set beam.elements=16 -q 2> "$work/second.txt"; rc=$?
  [ $rc = 1 ] && grep -q "another slidelink sweep is running" "$work/second.txt" || fail "a second sweep in the same folder: exit $rc, $(cat "$work/second.txt")"
  kill -TERM $pid; wait $pid; rc=$?
  [ $rc = 143 ] || fail "stopped sweep exited $rc"
  n=$(ls "$work"/r/runs/*/result.json 2>/dev/null | wc -l)
  [ "$n" -ge 3 ] && [ "$n" -lt 12 ] || fail "$n of 12 runs done when stopped: not midway"
  [ -z "$(find "$work/r" -name '.*part*')" ] || fail "temporaries left after SIGTERM: $(find "$work/r" -name '.*part*')"
  [ ! -e "$work/r/summary.csv" ] || fail "a summary of a stopped sweep"
  sleep 0.2
  [ -z "$(pids_matching "sweep-run $work/r ")" ] || fail "workers left running after SIGTERM"
  for f in "$work"/r/runs/*/result.json; do stat -c '%n %i %Y' "$f"; done | sort > "$work/before.txt"
  started_before=$(grep -c '^start ' "$work/r/sweep.log")
  "$exe" sweep "$spec" --out "$work/r" --jobs 2 --set beam.elements=16 2> "$work/resume.txt" || fail "resumed sweep: $(cat "$work/resume.txt")"
  grep -q "12 runs ($((12 - n)) now, $n done before)" "$work/resume.txt" || fail "resume: $(cat "$work/resume.txt")"
  # Runs finished before the stop: untouched (same inode, same time), never started again.
  while read -r f inode mtime; do
    [ "$(stat -c '%i %Y' "$f")" = "$inode $mtime" ] || fail "$f rewritten on resume"
    id=$(basename "$(dirname "$f")")
    [ "$(grep -c "^start $id" "$work/r/sweep.log")" = 1 ] || fail "run $id started again on resume"
  done < "$work/before.txt"
  check_outputs "$work/r"
  [ "$(grep -c '^start ' "$work/r/sweep.log")" -le $((started_before + 12 - n)) ] || fail "more starts than runs left"
  diff <(untimed "$work/ref/summary.csv") <(untimed "$work/r/summary.csv") || fail "resumed summary differs from an uninterrupted sweep's"
  # A worker killed mid-run (as an out-of-memory kill would): its run is
  # recorded as crashed, a new worker carries on, a rerun redoes only it.
  # (The kill can land between a run's result and its answer: then nothing
  # crashed and the attempt is repeated, in a new folder.)
  for attempt in 1 2 3; do
    rm -rf "$work/c"
    "$exe" sweep "$spec" --out "$work/c" --jobs 2 -q --set beam.elements=16 2> "$work/crash.txt" & pid=$!
    for _ in $(seq 1 2000); do
      [ "$(ls "$work"/c/runs/*/result.json 2>/dev/null | wc -l)" -ge 2 ] && break
      sleep 0.005
    done
    victim=$(pids_matching "sweep-run $work/c --index -" | head -1)
    [ -n "$victim" ] && kill -KILL "$victim"
    wait $pid; rc=$?
    [ $rc = 0 ] || break
  done
  [ $rc = 3 ] && grep -q "killed by signal 9" "$work/crash.txt" || fail "sweep with a killed worker: exit $rc, $(cat "$work/crash.txt")"
  [ "$(rows "$work/c/summary.csv" ',crashed,137,')" = 1 ] && [ "$(rows "$work/c/summary.csv" ',ok,')" = 11 ] \
    || fail "expected 1 crashed and 11 ok runs: $(cut -d, -f1-7 "$work/c/summary.csv")"
  "$exe" sweep "$spec" --out "$work/c" --jobs 2 --set beam.elements=16 2> "$work/crash2.txt" || fail "rerun after a crash: $(cat "$work/crash2.txt")"
  grep -q "12 runs (1 now, 11 done before)" "$work/crash2.txt" || fail "rerun after a crash: $(cat "$work/crash2.txt")"
  diff <(untimed "$work/ref/summary.csv") <(untimed "$work/c/summary.csv") || fail "summary after the crashed run was redone differs"
  ;;
parallel)
  command -v parallel >/dev/null 2>&1 || skip "GNU parallel is not installed (Debian: parallel)"
  parallel --version 2>/dev/null | head -1 | grep -q "GNU parallel" || skip "parallel is not GNU parallel"
  local_sweep
  "$exe" sweep "$spec" --out "$work/par" --emit parallel --chunk-size 2 2> "$work/emit.txt" || fail "--emit parallel: $(cat "$work/emit.txt")"
  [ "$(wc -l < "$work/par/parallel.txt")" = 6 ] || fail "expected 6 command lines of 2 runs: $(cat "$work/par/parallel.txt")"
  [ ! -e "$work/par/sweep.log" ] || fail "--emit ran something"
  parallel --will-cite --jobs 2 --halt now,fail=1 < "$work/par/parallel.txt" || fail "GNU parallel"
  "$exe" sweep-collect "$work/par" -q || fail "sweep-collect after parallel"
  check_outputs "$work/par"
  compare "$work/par"
  ;;
slurm)
  for c in sbatch slurmctld slurmd munged; do command -v $c >/dev/null 2>&1 || skip "$c is not installed (Debian: slurm-wlm, munge)"; done
  [ "$(id -u)" = 0 ] || skip "slurmd runs as root here (the test starts its own single-node cluster)"
  local_sweep
  s=$work/slurm; mkdir -p "$s/state" "$s/spool" "$s/munge" && chmod 700 "$s/munge"
  host=$(hostname -s)
  port=$(( 20000 + RANDOM % 20000 ))
  # The node as slurmd sees it (CPUs, sockets, memory); no cgroups (a
  # container may have none): processes tracked by parent id, no task binding.
  node=$(slurmd -C | head -1)
  cat > "$s/slurm.conf" <<EOF
ClusterName=slidelinktest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$s/munge/sock
SlurmctldPort=$port
SlurmdPort=$((port + 1))
StateSaveLocation=$s/state
SlurmdSpoolDir=$s/spool
SlurmctldPidFile=$s/slurmctld.pid
SlurmdPidFile=$s/slurmd.pid
SlurmctldLogFile=$s/slurmctld.log
SlurmdLogFile=$s/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
MpiDefault=none
ReturnToService=2
MinJobAge=2
KillWait=2
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF=$s/slurm.conf
  mungekey --create --keyfile="$s/munge/munge.key" 2>/dev/null || dd if=/dev/urandom of="$s/munge/munge.key" bs=1 count=1024 2>/dev/null
  chmod 600 "$s/munge/munge.key"
  cleanup_extra='scontrol shutdown >/dev/null 2>&1; sleep 0.5; for p in "$s"/slurmd.pid "$s"/slurmctld.pid "$s"/munge/munged.pid; do [ -f "$p" ] && kill "$(cat "$p")" 2>/dev/null; done; sleep 0.3'
  munged --force --socket="$s/munge/sock" --key-file="$s/munge/munge.key" --log-file="$s/munged.log" \
    --pid-file="$s/munge/munged.pid" --seed-file="$s/munge/seed" || fail "munged: $(cat "$s/munged.log")"
  slurmctld -f "$SLURM_CONF" || fail "slurmctld: $(cat "$s/slurmctld.log")"
  slurmd -f "$SLURM_CONF" || fail "slurmd: $(cat "$s/slurmd.log")"
  for _ in $(seq 1 150); do
    [ "$(sinfo -h -o %T 2>/dev/null)" = idle ] && break
    sleep 0.2
  done
  [ "$(sinfo -h -o %T 2>/dev/null)" = idle ] || fail "the node did not come up: $(sinfo 2>&1; tail -5 "$s/slurmctld.log" "$s/slurmd.log")"
  "$exe" sweep "$spec" --out "$work/sl" --emit slurm --chunk-size 5 2> "$work/emit.txt" || fail "--emit slurm: $(cat "$work/emit.txt")"
  grep -q '^#SBATCH --array=0-2$' "$work/sl/sweep.sbatch" || fail "expected 3 array tasks: $(cat "$work/sl/sweep.sbatch")"
  timeout 120 sbatch --wait "$work/sl/sweep.sbatch" > "$work/sbatch.txt" 2>&1 || fail "sbatch --wait: $(cat "$work/sbatch.txt"; cat "$work"/sl/slurm/*.out; tail -5 "$s/slurmd.log")"
  [ "$(ls "$work"/sl/slurm/*.out | wc -l)" = 3 ] || fail "expected 3 task logs"
  "$exe" sweep-collect "$work/sl" -q || fail "sweep-collect after Slurm"
  check_outputs "$work/sl"
  compare "$work/sl"
  ;;
guard)
  specdir=$(cd "$(dirname "$spec")" && pwd)
  sed "s|\"base\": \"|\"base\": \"$specdir/|" "$spec" > "$work/grid.json"
  # A folder whose driver runs (its lock held here, as the driver holds it): --emit writes nothing.
  "$exe" sweep "$work/grid.json" --out "$work/g" --emit parallel 2> /dev/null || fail "--emit parallel"
  sums() { (cd "$work/g" && find . -type f ! -name sweep.lock -print0 | sort -z | xargs -0 md5sum); }
  sums > "$work/before.txt"
  for emit in parallel slurm; do
    flock "$work/g/sweep.lock" "$exe" sweep "$work/grid.json" --out "$work/g" --emit $emit --set beam.elements=6 2> "$work/e.txt"
    rc=$?
    [ $rc = 1 ] && grep -q "another slidelink sweep is running in .*sweep.lock is locked; nothing written" "$work/e.txt" \
      || fail "--emit $emit beside a running driver: exit $rc, $(cat "$work/e.txt")"
    sums | diff "$work/before.txt" - > /dev/null || fail "--emit $emit beside a running driver replaced files"
  done
  # No axis, no sweep; a chunk of 0 runs is no chunk.
  printf '{"base": "%s/../../cases/fig07_deploy_rotate.json", "axes": []}' "$specdir" > "$work/none.json"
  "$exe" sweep "$work/none.json" --out "$work/none" 2> "$work/e.txt"; rc=$?
  [ $rc = 2 ] && grep -q "axes: is empty" "$work/e.txt" && [ ! -e "$work/none" ] || fail "\"axes\": []: exit $rc, $(cat "$work/e.txt")"
  for emit in parallel slurm; do
    "$exe" sweep "$work/grid.json" --out "$work/c0" --emit $emit --chunk-size 0 2> "$work/e.txt"; rc=$?
    [ $rc = 2 ] && grep -q -- "--chunk-size 0: must be at least 1" "$work/e.txt" && [ ! -e "$work/c0" ] \
      || fail "--chunk-size 0 ($emit): exit $rc, $(cat "$work/e.txt")"
  done
  # plot-sweep: 10 end masses (groups), 3 step limits on x of which the first fails every run.
  printf '{"base": "%s/../../cases/fig07_deploy_rotate.json", "axes": [
    {"key": "solver.max_steps", "values": [3, 100000, 200000]},
    {"key": "beam.end_mass", "from": 0, "to": 9, "count": 10}]}' "$specdir" > "$work/ten.json"
  "$exe" sweep "$work/ten.json" --out "$work/ten" --set duration=0.2 -q 2> "$work/e.txt"; rc=$?
  [ $rc = 3 ] || fail "the 10-group sweep with failing runs: exit $rc, $(cat "$work/e.txt")"
  [ "$(rows "$work/ten/summary.csv" ',failed,')" = 10 ] || fail "expected 10 failed runs: $(cat "$work/ten/summary.csv")"
  if "$exe" --help | grep -q plot-sweep; then
    "$exe" plot-sweep "$work/ten" --x solver.max_steps --y peak_abs_tip_m --group beam.end_mass --png "$work/ten.png" 2> "$work/p.txt" \
      || fail "plot-sweep of 10 groups: $(cat "$work/p.txt")"
    grep -q "10 failed runs marked at the bottom of the plot" "$work/p.txt" || fail "failed runs not marked: $(cat "$work/p.txt")"
    [ "$(head -c 8 "$work/ten.png" | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a ] || fail "plot-sweep wrote no PNG"
  fi
  ;;
*) fail "unknown mode $mode" ;;
esac
echo "PASS: sweep $mode"
