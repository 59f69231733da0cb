#!/bin/sh
# The C++ core under AddressSanitizer (with LeakSanitizer) and UndefinedBehaviorSanitizer: every
# C++ test, then a short run of the Python module (scripts/sanitizers/python_smoke.py). The first
# report fails the step (-fno-sanitize-recover; halt_on_error). docs/running.md says what it covers.
# Expects scripts/install.sh to have run; scripts/test.sh runs it after the other tests.
set -eu
cd "$(dirname "$0")/.."
jobs=$(nproc 2>/dev/null || echo 2)
build=build/sanitize
# -O1 -g1: the sanitizers' usual optimization and line tables for the reports, at about half the
# compile time of -O2 -g (docs/running.md).
cmake -S . -B $build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
    -DVO2SIM_SANITIZE="address;undefined" -DVO2SIM_BUILD_TESTS=ON -DVO2SIM_BUILD_EXAMPLES=OFF \
    -DVO2SIM_BUILD_PYTHON=ON -DPython_EXECUTABLE="$PWD/.venv/bin/python" \
    -Dpybind11_DIR="$(.venv/bin/python -m pybind11 --cmakedir)" >/dev/null
cmake --build $build -j "$jobs"
export ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# Left out: the installed-package tests (they build the examples again, without the sanitizers),
# and the two slowest, 57 and 25 s of the job's 118 s under the sanitizers (2026-12-22): every
# integrator's failure report (CVODE's is AFailedIntegrationIsReportedWithTimeAndState, CPodes and
# Runge-Kutta-Merson run in TheThreeIntegratorsAgree) and the discrete units on the Simbody path
# (the compiled path's run in DiscreteRecruitmentMeetsTheAccuracyBarOfItsOwnReference).
ctest --test-dir $build --output-on-failure -j "$jobs" \
    -E "^(install_package|find_package_consumer|KneeExtensionTask\.AFailedIntegrationIsReportedByEveryIntegrator|KneeExtensionTask\.DiscreteRecruitmentAgreesWithTheSimbodyPathAndCPodes)$"

# The Python module, built here with the sanitizers, beside a copy of the package's Python files.
# The interpreter is not instrumented, so the ASan runtime (and libstdc++, whose exceptions it
# intercepts) must load first; CPython's own allocations at exit are not vo2sim's, so leak
# detection is off for this step (the C++ tests above check the core's).
smoke=$build/python-smoke
rm -rf $smoke
mkdir -p $smoke
cp -r bindings/vo2sim $smoke/
cp -r models $smoke/vo2sim/models
cp $build/bindings/_core*.so $smoke/vo2sim/
LD_PRELOAD="$(gcc -print-file-name=libasan.so) $(gcc -print-file-name=libstdc++.so)" \
ASAN_OPTIONS=detect_leaks=0:halt_on_error=1 PYTHONPATH=$smoke \
    .venv/bin/python scripts/sanitizers/python_smoke.py
