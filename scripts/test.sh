#!/usr/bin/env bash
# Set up, build, and run the whole test suite (unit, closed-loop and CLI tests) with CTest; then build the
# randomised (fuzz) tests under AddressSanitizer + UndefinedBehaviorSanitizer and run them too.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE= -DCMAKE_CXX_FLAGS=-O1 -DQUADTRACK_SANITIZE=ON -DQUADTRACK_BUILD_BENCHMARKS=OFF
cmake --build build-asan -j"$(nproc)" --target quadtrack_fuzz_tests
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan -R '^Fuzz\.' --output-on-failure
