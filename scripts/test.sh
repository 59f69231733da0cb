#!/bin/sh
# Build and run every test: the C++ tests (ctest) and the Python tests (pytest).
# Expects scripts/install.sh to have run. Exits non-zero if any test fails.
set -eu
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build/cpp -G Ninja -DCMAKE_BUILD_TYPE=Release -DVO2SIM_BUILD_TESTS=ON >/dev/null
cmake --build build/cpp -j "$jobs"
ctest --test-dir build/cpp --output-on-failure -j "$jobs"
# The browser and OpenSim checks skip where those tools are missing; here, where install.sh has
# installed them, a missing one fails instead of passing unchecked.
VO2SIM_REQUIRE_TOOLS=1 .venv/bin/python -m pytest -q --durations=25 tests/python
# The C++ core under AddressSanitizer and UndefinedBehaviorSanitizer (docs/running.md).
sh scripts/test_sanitizers.sh
