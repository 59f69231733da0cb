import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
#: The committed reference numbers (tests/data/README.md says where each comes from).
DATA = ROOT / "tests" / "data"


#: The tiers of the suite (pyproject.toml registers them; all run in CI): what a test calls marks
#: it, so that the marks cannot drift from the code. `slow` is set by hand on the tests measured
#: above 5 s on 2 cores (`--durations` in scripts/test.sh records them on every run).
TIER_CALLS = {
    "external": ("require_opensim(", "opensim_reading(", "assert_images_load_in_chromium("),
    "cluster": ("LocalCluster(", "_dask("),
}


def _sources(item):
    """The source of a test and of the fixtures it uses (what it calls, directly or through them)."""
    import inspect
    funcs = [getattr(item, "function", None)]
    info = getattr(item, "_fixtureinfo", None)
    for defs in (info.name2fixturedefs.values() if info else ()):
        funcs += [d.func for d in defs]
    out = []
    for f in funcs:
        try:
            out.append(inspect.getsource(f))
        except (OSError, TypeError):
            pass
    return "\n".join(out)


def pytest_collection_modifyitems(config, items):
    for item in items:
        src = _sources(item)
        for mark, calls in TIER_CALLS.items():
            if any(c in src for c in calls):
                item.add_marker(getattr(pytest.mark, mark))


def run_cli(*args, check=False, **kw):
    """Run the vo2sim command line in a subprocess (as a user would); `kw` goes to subprocess.run
    (timeout, cwd, env)."""
    proc = subprocess.run([sys.executable, "-m", "vo2sim", *map(str, args)], capture_output=True, text=True, **kw)
    if check and proc.returncode != 0:
        raise AssertionError(f"vo2sim {' '.join(args)} failed:\n{proc.stderr}")
    return proc


def run_cli_in_process(*args, time_limit_s: int = 120):
    """The command line called in this process (vo2sim.cli.main), returned as run_cli returns
    it: for the bad-input cases, which are refused before any simulation, without a Python
    start-up each (test_fuzz_inputs keeps one subprocess test of the installed command beside
    them). A call past `time_limit_s` fails the test instead of hanging the suite."""
    import contextlib
    import io
    import signal
    from vo2sim.cli import main

    def too_long(signum, frame):
        raise TimeoutError(f"vo2sim {' '.join(map(str, args))}: still running after {time_limit_s} s")

    out, err = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, too_long)
    signal.alarm(time_limit_s)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main([str(a) for a in args])
            except SystemExit as e:  # argparse's usage errors
                code = e.code if isinstance(e.code, int) else 1
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())


@pytest.fixture
def cli():
    return run_cli


def missing_tool(reason: str):
    """Skip a test whose tool (Chromium, OpenSim) is missing, with the reason; fail instead when
    VO2SIM_REQUIRE_TOOLS is set, as scripts/test.sh (so CI) does where install.sh installed them:
    there a missing tool must not pass as a silently skipped check."""
    if os.environ.get("VO2SIM_REQUIRE_TOOLS"):
        pytest.fail("VO2SIM_REQUIRE_TOOLS is set and a tool is missing: " + reason)
    pytest.skip(reason)


def require_opensim():
    """OpenSim 4.6 importable in a separate process (it is never imported beside vo2sim)."""
    proc = subprocess.run([sys.executable, "-c", "import opensim"], capture_output=True, text=True)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or [""])[-1]
        missing_tool("OpenSim 4.6 is not importable in this Python (pip install opensim==4.6): " + last)


def data_json(name: str) -> dict:
    """A committed reference document of tests/data."""
    import json
    return json.loads((DATA / name).read_text())


def opensim_reading(osim_path, knee: bool = False) -> dict:
    """``osim_path`` as OpenSim 4.6 reads it, in the terms of vo2sim's importer (the worker of
    scripts/make_test_reference_data.py, in its own process: OpenSim is never imported beside
    vo2sim); with ``knee``, gait2392's right leg, its composite shank + foot and knee paths.
    A missing OpenSim is a missing tool (require_opensim)."""
    import json
    require_opensim()
    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "make_test_reference_data.py"), "--opensim-worker",
                           str(osim_path), *(["--knee"] if knee else [])], capture_output=True, text=True, timeout=300)
    if proc.returncode != 0:
        raise AssertionError(f"OpenSim could not read {osim_path}:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout)


def run_outcome(path):
    """What a resumed run must repeat of the uninterrupted one (a predict results.json at
    `path`): per load, the winner's parameters and rate and every trial's best cost per
    generation."""
    import json
    d = json.loads(open(path).read())
    return [(l["load_W"], l["parameters"], l["metabolic_rate_W"], [t["best_cost_per_generation"] for t in l["trials"]])
            for l in d["loads"]]


def checkpoint_generation(checkpoint) -> int:
    """The generation an optimizer checkpoint (a path) records; 0 before it is written."""
    import json
    try:
        return json.loads(checkpoint.read_text())["generation"]
    except (OSError, ValueError, KeyError):  # not written yet, or mid-replacement
        return 0


def wait_for_generation(checkpoint, generation: int, proc=None, timeout_s: float = 120.0) -> bool:
    """Wait until `checkpoint` records `generation` (True), or `timeout_s` passes or the process
    `proc` ends first (False)."""
    import time
    deadline = time.time() + timeout_s
    while time.time() < deadline and (proc is None or proc.poll() is None):
        if checkpoint_generation(checkpoint) >= generation:
            return True
        time.sleep(0.02)
    return checkpoint_generation(checkpoint) >= generation


def kill_at_generation(proc, checkpoint, generation: int = 2, timeout_s: float = 120.0) -> None:
    """SIGKILL ``proc`` once its optimizer checkpoint (a path) records ``generation`` (or after
    ``timeout_s``), and reap it: the kill -9 of the resume tests."""
    import signal
    wait_for_generation(checkpoint, generation, timeout_s=timeout_s)
    proc.send_signal(signal.SIGKILL)
    proc.wait()


def assert_images_load_in_chromium(page: str, tmp_path, at_least: int = 1):
    """A self-contained HTML page (no network) whose every image loads in headless Chromium
    (Debian's chromium; skipped with the reason when it is missing)."""
    import shutil
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        missing_tool("needs Debian's chromium (scripts/install.sh installs it)")
    assert "http://" not in page and "https://" not in page  # self-contained
    n = page.count("<img ")
    assert n >= at_least
    probe = tmp_path / "probe.html"
    probe.write_text(page.replace("</body>", "<script>window.onload=function(){var i=document.images,k=0;"
                                  "for(var j=0;j<i.length;j++){if(i[j].complete&&i[j].naturalWidth>0)k++;}"
                                  "document.title='loaded '+k+' of '+i.length;};</script></body>"))
    r = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=5000",
                        "--dump-dom", probe.as_uri()], capture_output=True, text=True, timeout=120)
    assert f"<title>loaded {n} of {n}</title>" in r.stdout, r.stderr[-500:]
