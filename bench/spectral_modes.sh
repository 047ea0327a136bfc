#!/usr/bin/env bash
# Self-convergence of the spectral reference in its number of modes (issue 12):
# for each case, RMS and max difference of 24 and 32 modes from 40 (rtol 1e-9),
# relative to the peak tip deflection, and the CPU time of each run. docs/spectral.md.
#   bench/spectral_modes.sh [CASE.json ...]
set -euo pipefail
cd "$(dirname "$0")/.."
cases=("$@")
[ ${#cases[@]} -gt 0 ] || cases=(cases/fig*.json)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf "%-32s %-22s %-22s %s\n" case "24 modes rms (max)" "32 modes rms (max)" "ms at 24 / 32 / 40"
for c in "${cases[@]}"; do
  ms=""
  for P in 24 32 40; do
    t=$(build/slidelink run "$c" --set formulation=consistent --set beam.discretisation=spectral \
        --set beam.modes=$P --set solver.rtol=1e-9 --set solver.atol=1e-16 --csv "$tmp/$P.csv" 2>&1 |
        sed -n 's/.*, \([0-9.]*\) ms)$/\1/p')
    ms="$ms ${t%.*}"
  done
  diff() {  # rms (max) of column 3 of $1 against $2, relative to the peak of $2
    paste -d, "$1" "$2" | awk -F, -v n="$(head -1 "$1" | tr ',' '\n' | wc -l)" 'NR > 1 {
      d = $3 - $(n + 3); s += d * d; k++; if (d < 0) d = -d; if (d > m) m = d
      p = $(n + 3); if (p < 0) p = -p; if (p > pk) pk = p }
      END { printf "%.2e (%.1e)", sqrt(s / k) / pk, m / pk }'
  }
  printf "%-32s %-22s %-22s %s\n" "$(basename "$c" .json)" "$(diff "$tmp/24.csv" "$tmp/40.csv")" \
    "$(diff "$tmp/32.csv" "$tmp/40.csv")" "$ms"
done
