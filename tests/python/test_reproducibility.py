"""The same search on two x86-64 machines (vo2sim.reproducibility): two machines are emulated on
this one by the code paths their CPUs would make the libraries select (OpenBLAS's kernel family,
glibc's libm variant), which is where two machines part. Without pinning the emulated machines'
searches differ; vo2sim predict pins the portable paths, and then they agree bit for bit."""
import json
import os
import subprocess
import sys

import pytest

from vo2sim import reproducibility as rp

#: Two CPUs as the libraries would see them: one with OpenBLAS's Nehalem kernels and glibc's native
#: libm variant, one with Sandybridge kernels and no FMA (each kernel family runs on any CPU that
#: numpy's wheels run on with AVX).
MACHINE_A = {"OPENBLAS_CORETYPE": "Nehalem", "GLIBC_TUNABLES": ""}
MACHINE_B = {"OPENBLAS_CORETYPE": "Sandybridge", "GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}

TINY = ["predict", "--preset", "quick", "--loads", "23.5", "--trials", "1", "--optimizer", "cmaes", "--population-size", "6",
        "--max-generations", "5", "--cycles", "1", "--start", "typical", "--sigma0", "0.05", "--no-report", "--quiet"]


def _machine_env(machine: dict, native: bool) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in rp.PINNED_ENVIRONMENT and k != rp.OPT_OUT}
    env.update({k: v for k, v in machine.items() if v})
    if native:
        env[rp.OPT_OUT] = "1"
    return env


def _search(tmp_path, name: str, machine: dict, native: bool) -> dict:
    out = tmp_path / name
    r = subprocess.run([sys.executable, "-m", "vo2sim", *TINY, "--out", str(out)], capture_output=True, text=True,
                       env=_machine_env(machine, native), timeout=600)
    assert r.returncode == 0, r.stderr
    return json.loads((out / "results.json").read_text())


def _costs(doc: dict) -> list:
    return [t["best_cost_per_generation"] for load in doc["loads"] for t in load["trials"]]


@pytest.mark.slow
def test_two_emulated_machines_part_without_pinning_and_agree_with_it(tmp_path):
    native_a = _search(tmp_path, "native_a", MACHINE_A, native=True)
    native_b = _search(tmp_path, "native_b", MACHINE_B, native=True)
    assert native_a["numerics"]["optimizer"]["openblas_core"] != native_b["numerics"]["optimizer"]["openblas_core"]
    assert not native_a["numerics"]["optimizer"]["pinned"]
    # The cause, shown: the same seed, two searches (pycma's first step already differs).
    assert native_a["loads"][0]["parameters"] != native_b["loads"][0]["parameters"]
    pinned_a = _search(tmp_path, "pinned_a", MACHINE_A, native=False)
    pinned_b = _search(tmp_path, "pinned_b", MACHINE_B, native=False)
    for doc in (pinned_a, pinned_b):
        assert doc["numerics"]["optimizer"]["pinned"]
        assert all(fp["pinned"] for fp in doc["numerics"]["simulations"])
    assert rp.same_numerics(pinned_a["numerics"]["optimizer"], pinned_b["numerics"]["optimizer"])
    assert _costs(pinned_a) == _costs(pinned_b)
    assert pinned_a["loads"][0]["parameters"] == pinned_b["loads"][0]["parameters"]
    assert pinned_a["loads"][0]["metabolic_rate_W"] == pinned_b["loads"][0]["metabolic_rate_W"]


def test_the_pinned_environment_keeps_other_glibc_tunables_and_is_recognized():
    env = rp.pinned_environment({"GLIBC_TUNABLES": "glibc.malloc.check=3:glibc.cpu.hwcaps=-AVX512F", "X": "1"})
    assert env["X"] == "1"
    assert env["GLIBC_TUNABLES"].split(":") == ["glibc.malloc.check=3", rp.PINNED_ENVIRONMENT["GLIBC_TUNABLES"]]
    assert rp.is_pinned(env)
    assert not rp.is_pinned({**env, "OPENBLAS_CORETYPE": "Haswell"})
    assert not rp.is_pinned({})


@pytest.mark.parametrize("args", [["numerics", "--json"], ["muscle", "info", "--json"]])
def test_only_the_searches_reexecute_pinned(args):
    # `vo2sim numerics` reports the environment it was started with: a command that does not
    # search is not re-executed.
    env = _machine_env(MACHINE_A, native=False)
    r = subprocess.run([sys.executable, "-m", "vo2sim", *args], capture_output=True, text=True, env=env, timeout=120)
    assert r.returncode == 0, r.stderr
    if args[0] == "numerics":
        fp = json.loads(r.stdout)
        assert not fp["pinned"] and fp["openblas_core"] == "Nehalem"
    line = subprocess.run([sys.executable, "-m", "vo2sim", "numerics", "--env"], capture_output=True, text=True,
                          env=env, timeout=120).stdout.split()
    assert dict(w.split("=", 1) for w in line) == {k: v for k, v in rp.PINNED_ENVIRONMENT.items()}


def test_compare_widens_its_tolerances_when_the_numerics_differ(tmp_path):
    from vo2sim.predict import compare_results
    from vo2sim.predict.baseline import COMPARE_TOLERANCES, CROSS_NUMERICS_TOLERANCES
    doc = _search(tmp_path, "run", MACHINE_A, native=False)
    moved = json.loads(json.dumps(doc))
    # A rate 2.5 % off: beyond the same-numerics tolerance, within the cross-numerics one.
    assert COMPARE_TOLERANCES["metabolic_rate_W"] < 0.025 < CROSS_NUMERICS_TOLERANCES["metabolic_rate_W"]
    moved["loads"][0]["metabolic_rate_W"] *= 1.025
    ok, lines = compare_results(moved, doc)
    assert not ok and not any("different numerics" in l for l in lines)
    moved["numerics"]["optimizer"]["openblas_core"] = "SkylakeX"
    ok, lines = compare_results(moved, doc)
    assert ok and any("different numerics" in l for l in lines)
    del moved["numerics"]  # a results file from before the record: not known to compute alike
    assert compare_results(moved, doc)[0]
