"""A short run of the Python module built under AddressSanitizer and UndefinedBehaviorSanitizer
(scripts/test_sanitizers.sh): the paths the C++ tests do not take through the bindings. A report
ends the process with a non-zero status; a wrong number fails an assertion."""
import math
import os
import sys
import tempfile

import numpy as np

import vo2sim
from vo2sim import Muscle
from vo2sim.predict import PRESETS, predict
from vo2sim.task import KneeTask

assert "python-smoke" in vo2sim.__file__, f"not the sanitized build: {vo2sim.__file__}"

# A muscle: isometric, a work loop, and a refused parameter (an exception through the bindings).
m = Muscle(1000.0, 0.1, 0.2, Lmax=1.4, slow_fraction=0.5)
iso = m.isometric(excitation=1.0, duration_s=0.5)
assert iso.force_N[-1] > 0
wl = m.workloop(frequency_Hz=1.0, cycles=1)
try:
    m.isometric(excitation=2.0)
    raise AssertionError("an excitation of 2 was accepted")
except vo2sim.InvalidParameterError:
    pass

# The knee task: one simulation, a threaded batch with a failing member, the Simbody path.
task = KneeTask()
p = task.typical_parameters()
one = task.simulate(p, load_W=23.5, num_cycles=1)
assert math.isfinite(one.metabolic_rate_W)
P = np.tile(p, (6, 1))
P[1:, 0] = np.linspace(0.2, 0.9, 5)
batch = task.simulate_batch(P, threads=2, load_W=23.5, num_cycles=1)
assert batch.metabolic_rate_W[0] == one.metabolic_rate_W
P[3, 0] = -1.0  # an impossible amplitude: the batch is refused, naming the set
try:
    task.simulate_batch(P, threads=2, load_W=23.5, num_cycles=1)
    raise AssertionError("an amplitude of -1 was accepted")
except vo2sim.InvalidParameterError as e:
    assert "parameter set 3" in str(e)
rkm = task.simulate(p, load_W=23.5, num_cycles=1, integrator="rkmerson")
assert abs(rkm.metabolic_rate_W / one.metabolic_rate_W - 1) < 1e-2

# Two generations of a search, with its checkpoint and resume.
import dataclasses
s = dataclasses.replace(PRESETS["quick"], loads_W=(23.5,), trials=1, optimizer="cmaes", population_size=4,
                        num_cycles=1, start="typical", max_generations=2)
with tempfile.TemporaryDirectory() as d:
    doc = predict(s, os.path.join(d, "run"), log=open(os.devnull, "w"))
    assert len(doc["loads"]) == 1
print("sanitizer smoke run: no report", file=sys.stderr)
