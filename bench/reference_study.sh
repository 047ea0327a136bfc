#!/usr/bin/env bash
# The FE model against the independent spectral reference (issue 12): for
# each case and each transition element, `slidelink converge --reference
# spectral` at n = 4..64, one CSV per run in OUT_DIR, and one summary table
# (RMS / max error of peak per n) on stdout. Results: docs/spectral.md.
#   bench/reference_study.sh [OUT_DIR] [CASE.json ...]
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-out/reference_study}
shift || true
cases=("$@")
if [ ${#cases[@]} -eq 0 ]; then
  cases=(cases/fig*.json cases/stress/deep_retraction.json cases/stress/fast_deploy_spin.json
         cases/stress/violent_accel_near_buckling.json cases/stress/spin_up_full_turn.json
         cases/stress/steady_spin_resonance.json)
fi
mkdir -p "$out"
printf "%-36s %-13s %s\n" case element "rms/peak (max/peak) at n = 4 8 16 32 64"
for c in "${cases[@]}"; do
  name=$(basename "$c" .json)
  for e in free_segment full_length; do
    csv="$out/${name}_$e.csv"
    build/slidelink converge "$c" --reference spectral --set formulation=consistent \
      --set beam.transition_element=$e --elements 4,8,16,32,64 --csv "$csv" > "$out/${name}_$e.txt"
    printf "%-36s %-13s %s\n" "$name" "$e" \
      "$(awk -F, 'NR > 1 { printf "%.2e (%.1e)  ", $5, $3 }' "$csv")"
  done
done
