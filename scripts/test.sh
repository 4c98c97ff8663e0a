#!/usr/bin/env bash
# Set up, build, and run the whole test suite (unit, closed-loop and CLI tests) with CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
ctest --test-dir build --output-on-failure -j"$(nproc)"
