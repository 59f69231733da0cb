#!/bin/sh
# Install everything vo2sim needs on Debian 12 (run as root): Debian packages, a virtual
# environment in .venv with the Python dependencies, and vo2sim itself (C++ library and Python
# package, built by scikit-build-core). Safe to run again.
set -eu
cd "$(dirname "$0")/.."

if command -v apt-get >/dev/null 2>&1; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends \
        build-essential cmake ninja-build pkg-config git ca-certificates \
        python3 python3-dev python3-venv python3-pip \
        libsimbody-dev libsundials-dev libeigen3-dev libgtest-dev chromium >/dev/null
else
    echo "install.sh: apt-get not found; install the Debian 12 packages listed in this script by hand" >&2
fi

PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -c scripts/constraints.txt \
    numpy scipy matplotlib pybind11 scikit-build-core pytest hypothesis dask distributed cma jsonschema tqdm
# OpenSim 4.6 (it bundles its own Simbody): only for cross-checks and the benchmark baseline,
# always run in a separate process (vo2sim bench).
.venv/bin/python -m pip install -q -c scripts/constraints.txt opensim
# --no-build-isolation: build with the pinned scikit-build-core and pybind11 installed above.
.venv/bin/python -m pip install -q --no-build-isolation -c scripts/constraints.txt .
echo "install.sh: vo2sim $(.venv/bin/python -c 'import vo2sim; print(vo2sim.__version__)') installed in .venv"
