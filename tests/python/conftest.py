import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
#: The committed reference numbers (tests/data/README.md says where each comes from).
DATA = ROOT / "tests" / "data"


def run_cli(*args, check=False):
    """Run the vo2sim command line in a subprocess (as a user would)."""
    proc = subprocess.run([sys.executable, "-m", "vo2sim", *args], capture_output=True, text=True,
                          cwd=os.getcwd())
    if check and proc.returncode != 0:
        raise AssertionError(f"vo2sim {' '.join(args)} failed:\n{proc.stderr}")
    return proc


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


def kill_at_generation(proc, checkpoint, generation: int = 2, timeout_s: float = 120.0) -> None:
    """SIGKILL ``proc`` once its optimizer checkpoint (a path) records ``generation`` (or after
    ``timeout_s``), and reap it: the kill -9 of the resume tests."""
    import json
    import signal
    import time
    deadline = time.time() + timeout_s
    while time.time() < deadline:
        try:
            if json.loads(checkpoint.read_text())["generation"] >= generation:
                break
        except (OSError, ValueError, KeyError):  # not written yet, or mid-replacement
            pass
        time.sleep(0.05)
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
