#!/usr/bin/env bash
# Builds and runs every test: the Release build's whole ctest suite (unit, verification,
# integration: multi-process runs inside private network namespaces, which needs root or
# unprivileged user namespaces), then the unit and verification tests under ASan + UBSan.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
(cd build && ctest --output-on-failure -j1)
echo "== sanitizer build (ASan + UBSan): unit and verification tests"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DGLEB_SANITIZE=ON -DGLEB_BUILD_BENCH=OFF >/dev/null
cmake --build build-asan -j"$(nproc)" --target unit_verification_tests
# In parallel (one per core): these are in-process tests, none timed; serially they took
# ~10 of CI's 26 minutes.
(cd build-asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
  ctest --output-on-failure -j"$(nproc)" -L 'unit|verification')
echo "== libFuzzer: message decoders and the scene parser (bounded: 100000 inputs each)"
if command -v clang++ >/dev/null; then
  bash scripts/fuzz.sh --runs 100000
else
  echo "clang++ not installed: libFuzzer skipped (the unit suite's deterministic fuzzers ran)"
fi
