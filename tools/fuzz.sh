#!/usr/bin/env bash
# Runs one libFuzzer target for SECONDS (default 60):
#   tools/fuzz.sh fuzz_load|fuzz_set [SECONDS]
# Builds it with clang (ASan + UBSan + libFuzzer) in build-fuzz/, installing
# clang and libclang-rt-14-dev when missing. The corpus grows in
# out/fuzz/TARGET (seeded from fuzz/seeds/ and, for fuzz_load, cases/);
# a finding is written as out/fuzz/TARGET-crash-* and the script exits 1.
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:?usage: tools/fuzz.sh fuzz_load|fuzz_set [SECONDS]}
seconds=${2:-60}
case $target in
  fuzz_load) seeds=(fuzz/seeds/load cases cases/stress); dict=fuzz/dict/case.dict ;;
  fuzz_set) seeds=(fuzz/seeds/set); dict=fuzz/dict/set.dict ;;
  *) echo "tools/fuzz.sh: unknown target $target (fuzz_load, fuzz_set)" >&2; exit 2 ;;
esac
missing=()
for p in clang libclang-rt-14-dev cmake ninja-build libeigen3-dev nlohmann-json3-dev doctest-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DSLIDELINK_FUZZ=ON -DSLIDELINK_RENDER=OFF \
  -DSLIDELINK_BENCH=OFF -DSLIDELINK_SUNDIALS=OFF -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_FLAGS="-O1 -g1" >/dev/null
cmake --build build-fuzz --target "$target" >/dev/null
corpus=out/fuzz/$target
mkdir -p "$corpus"
# Leaks are findings too; a run that takes over 10 s on one input is one.
ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  "build-fuzz/fuzz/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -dict="$dict" \
  -artifact_prefix="out/fuzz/$target-" -print_final_stats=1 "$corpus" "${seeds[@]}"
