#!/usr/bin/env bash
# Runs libFuzzer targets for SECONDS (default 60):
#   tools/fuzz.sh fuzz_load|fuzz_set|fuzz_cli|all [SECONDS]
# `all` builds the three and runs them side by side (what CI does). Builds
# with clang (ASan + UBSan + libFuzzer) in build-fuzz/, installing clang and
# libclang-rt-14-dev when missing. Each corpus grows in out/fuzz/TARGET
# (seeded from fuzz/seeds/, and cases/ for fuzz_load); a finding is written
# as out/fuzz/TARGET-crash-* (or -leak-, -timeout-) and the script exits 1.
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:?usage: tools/fuzz.sh fuzz_load|fuzz_set|fuzz_cli|all [SECONDS]}
seconds=${2:-60}
case $target in
  fuzz_load|fuzz_set|fuzz_cli) targets=("$target") ;;
  all) targets=(fuzz_load fuzz_set fuzz_cli) ;;
  *) echo "tools/fuzz.sh: unknown target $target (fuzz_load, fuzz_set, fuzz_cli, all)" >&2; exit 2 ;;
esac
missing=()
for p in clang libclang-rt-14-dev cmake ninja-build libeigen3-dev nlohmann-json3-dev doctest-dev libcli11-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DSLIDELINK_FUZZ=ON -DSLIDELINK_RENDER=OFF \
  -DSLIDELINK_BENCH=OFF -DSLIDELINK_SUNDIALS=OFF -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="-O1 -g1" -DCMAKE_UNITY_BUILD=ON >/dev/null
cmake --build build-fuzz --target "${targets[@]}" >/dev/null

fuzz() {  # one target; absolute paths, since fuzz_cli runs its commands in a scratch directory
  local t=$1 dict seeds
  case $t in
    fuzz_load) seeds=(fuzz/seeds/load cases cases/stress cases/coupled); dict=fuzz/dict/case.dict ;;
    fuzz_set) seeds=(fuzz/seeds/set); dict=fuzz/dict/set.dict ;;
    fuzz_cli) seeds=(fuzz/seeds/cli); dict=fuzz/dict/cli.dict ;;
  esac
  mkdir -p "out/fuzz/$t"
  for i in "${!seeds[@]}"; do seeds[$i]=$PWD/${seeds[$i]}; done
  # Leaks are findings too; an input that takes over 10 s is one.
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "build-fuzz/fuzz/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -dict="$PWD/$dict" \
    -artifact_prefix="$PWD/out/fuzz/$t-" -print_final_stats=1 "$PWD/out/fuzz/$t" "${seeds[@]}" \
    > "out/fuzz/$t.log" 2>&1
}
pids=()
for t in "${targets[@]}"; do fuzz "$t" & pids+=($!); done
status=0
for i in "${!targets[@]}"; do
  t=${targets[$i]}
  if wait "${pids[$i]}"; then
    echo "fuzz: $t: $(grep -o 'Done [0-9]* runs in [0-9]* second(s)' "out/fuzz/$t.log"), no findings"
  else
    status=1
    echo "fuzz: $t FAILED (out/fuzz/$t.log):"; grep -E 'ERROR|SUMMARY|artifact' "out/fuzz/$t.log" | head -20
  fi
done
exit $status
