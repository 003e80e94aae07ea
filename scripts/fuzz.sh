#!/usr/bin/env bash
# libFuzzer on the message decoders and the scene parser (issue 15), with Debian's clang:
#   scripts/fuzz.sh [--runs N] [--seconds S]
# Builds fuzz/ in build-fuzz/ (clang, ASan + UBSan + libFuzzer), then runs each target for N
# inputs (default 20000) or S seconds, starting from the corpus in fuzz/corpus/<target>/
# (the shipped scenes for the parser; every input that ever crashed is kept there as a
# regression input). A crash leaves crash-* in build-fuzz/ and exits non-zero.
set -euo pipefail
cd "$(dirname "$0")/.."
runs=20000; seconds=0
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) runs="$2"; shift ;;
    --seconds) seconds="$2"; shift ;;
    *) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift
done
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not installed (Debian: clang)" >&2; exit 2; }
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DGLEB_FUZZ=ON \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DGLEB_BUILD_TESTS=OFF \
  -DGLEB_BUILD_BENCH=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_messages fuzz_scene fuzz_make_seeds
mkdir -p build-fuzz/corpus/fuzz_scene build-fuzz/corpus/fuzz_messages
cp scenes/*.toml scenes/paper/*.toml build-fuzz/corpus/fuzz_scene/
ASAN_OPTIONS=detect_leaks=0 build-fuzz/fuzz/fuzz_make_seeds build-fuzz/corpus/fuzz_messages
for d in fuzz/corpus/*/; do [ -d "$d" ] && cp "$d"* "build-fuzz/corpus/$(basename "$d")/" 2>/dev/null || true; done
limit=(-runs="$runs"); [ "$seconds" != 0 ] && limit=(-max_total_time="$seconds")
for t in fuzz_messages fuzz_scene; do
  echo "== $t"
  (cd build-fuzz && ASAN_OPTIONS=detect_leaks=0 "./fuzz/$t" "${limit[@]}" -timeout=5 \
     -max_len=65536 -print_final_stats=1 "corpus/$t" 2>&1 | tail -12)
done
