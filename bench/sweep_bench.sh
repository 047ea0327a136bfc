#!/usr/bin/env bash
# The sweep's orchestration targets (docs/sweep.md): 1000 runs of Fig. 7
# variants at n = 4 with --jobs 2. Prints
# - wall time against (sum of the runs' CPU times, summary.csv's cpu_s) / jobs;
# - the orchestration's CPU time per run: the worker processes' CPU beyond the
#   runs' own, plus the driver's (the driver prints it);
# - the time the workers spent runnable but waiting for a CPU (run_delay of
#   /proc/PID/schedstat, sampled every 0.1 s): on a shared machine that is the
#   other processes' share, and wall minus it per worker is what an idle
#   machine would have taken.
# Usage: bench/sweep_bench.sh [SLIDELINK] [JOBS] [OUT]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
exe=${1:-$here/../build/slidelink}
jobs=${2:-2}
out=${3:-/tmp/slidelink_sweep_bench_$$}
rm -rf "$out" "$out.delay"
echo "load before: $(uptime)"
t0=$(date +%s.%N)
"$exe" sweep "$here/sweep_fig07_1000.json" --out "$out" --jobs "$jobs" 2> "$out.log" & pid=$!
declare -A delay oncpu
while kill -0 $pid 2>/dev/null; do
  for w in $(pgrep -P $pid 2>/dev/null); do
    read -r c d _ < /proc/$w/schedstat 2>/dev/null && delay[$w]=$d && oncpu[$w]=$c || true
  done
  sleep 0.1
done
wait $pid || { cat "$out.log"; exit 1; }
t1=$(date +%s.%N)
echo "load after:  $(uptime)"
cat "$out.log"
wait_ns=0 cpu_ns=0
for w in "${!delay[@]}"; do wait_ns=$(( wait_ns + delay[$w] )); cpu_ns=$(( cpu_ns + oncpu[$w] )); done
awk -v n=${#delay[@]} -v c=$cpu_ns -v d=$wait_ns 'BEGIN { printf "workers (%d, sampled every 0.1 s): on a CPU %.2f s, runnable but waiting for one %.2f s\n", n, c / 1e9, d / 1e9 }'
awk -F, -v wall="$(echo "$t1 - $t0" | bc -l)" -v jobs="$jobs" -v waited="$wait_ns" '
  NR == 1 { for (i = 1; i <= NF; ++i) if ($i == "cpu_s") c = i; next }
  { cpu += $c; n++ }
  END {
    w = waited * 1e-9
    printf "runs %d, wall %.2f s, sum of the runs\x27 CPU %.2f s, / %d jobs = %.2f s: wall / (CPU / jobs) = %.3f\n", n, wall, cpu, jobs, cpu / jobs, wall / (cpu / jobs)
    printf "wall overhead per run: (wall x jobs - CPU) / runs = %.2f ms\n", 1e3 * (wall * jobs - cpu) / n
    printf "workers waited %.2f s for a CPU (run_delay): (wall - wait / jobs) / (CPU / jobs) = %.3f\n", w, (wall - w / jobs) / (cpu / jobs)
  }' "$out/summary.csv"
du -sh "$out" | sed 's/^/disk: /'
[ -n "${KEEP:-}" ] || rm -rf "$out" "$out.log"
