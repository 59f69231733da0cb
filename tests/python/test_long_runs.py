"""Faults a long run meets in use (vo2sim.runguard, docs/running.md): a second run on the same
directory, SIGINT, SIGTERM and SIGHUP, a disk that fills up, and the process's memory over
thousands of simulations. Each run that is stopped must resume to the uninterrupted run's numbers."""
import errno
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from conftest import ROOT, checkpoint_generation, run_cli, run_outcome, wait_for_generation
from vo2sim import _core, runguard
from predict_helpers import TINY_CLI as RUN, validate

GENERATIONS = 10


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    """The uninterrupted run's outcome."""
    out = tmp_path_factory.mktemp("whole") / "run"
    r = run_cli(*RUN, "--max-generations", str(GENERATIONS), "--out", str(out))
    assert r.returncode == 0, r.stderr
    return run_outcome(out / "results.json")


def _default_signals():
    # The run starts with the dispositions a terminal gives it, whatever the test runner's: a
    # runner started under nohup ignores SIGHUP, its children inherit that, and vo2sim keeps an
    # ignored signal ignored (vo2sim.runguard), as a user's nohup asks.
    for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(s, signal.SIG_DFL)


def _start(out, generations=GENERATIONS, quiet=True):
    args = [a for a in RUN if quiet or a != "--quiet"]
    return subprocess.Popen([sys.executable, "-m", "vo2sim", *args, "--max-generations", str(generations),
                             "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_signals)


# -- one live run per directory --------------------------------------------------------------------

def test_a_second_run_on_a_live_runs_directory_is_refused_naming_the_first(tmp_path):
    out = tmp_path / "run"
    first = _start(out, generations=400)
    try:
        wait_for_generation(out / "checkpoints" / "load0_trial0.json", 1)
        for args in ([*RUN, "--max-generations", "400"], [*RUN, "--max-generations", "400", "--resume"],
                     ["sensitivity", "--resume"]):  # the study's command takes the same lock
            r = run_cli(*args, "--out", str(out))
            assert r.returncode == 2, r.stderr
            assert f"is in use by another run (pid {first.pid} on " in r.stderr, r.stderr
            assert f"--max-generations 400 --out {out})" in r.stderr  # the holder's command line
        assert first.poll() is None, "the first run ended before the others were tried"
    finally:
        first.kill()
        first.wait()


def test_a_lock_left_by_a_killed_run_never_blocks_its_resume(tmp_path, whole):
    out = tmp_path / "run"
    first = _start(out)
    wait_for_generation(out / "checkpoints" / "load0_trial0.json", 2)
    first.send_signal(signal.SIGKILL)
    first.wait()
    assert not (out / "results.json").exists(), "the run finished before it could be killed"
    assert (out / runguard.LOCK_NAME).exists()  # the file stays; its lock went with the process
    r = run_cli(*RUN, "--max-generations", str(GENERATIONS), "--out", str(out), "--resume")
    assert r.returncode == 0, r.stderr
    assert run_outcome(out / "results.json") == whole
    assert (out / runguard.LOCK_NAME).read_text() == ""  # a run that ends takes its name with its lock


def test_the_lock_is_the_processs_own_a_second_lock_in_the_same_process_is_refused(tmp_path):
    """flock locks an open file description: a second run in the same process (a notebook's
    second call on a directory still in use) is refused as another process's would be."""
    with runguard.DirectoryLock(str(tmp_path), "predict"):
        with pytest.raises(runguard.RunLockedError, match=rf"in use by another run \(pid {os.getpid()} "):
            runguard.DirectoryLock(str(tmp_path), "sensitivity").acquire()
    with runguard.DirectoryLock(str(tmp_path), "predict"):  # released on leaving
        pass


def test_a_symbolic_link_planted_as_the_lock_is_refused(tmp_path):
    target = tmp_path / "elsewhere"
    target.write_text("not vo2sim's\n")
    out = tmp_path / "run"
    out.mkdir()
    os.symlink(target, out / runguard.LOCK_NAME)
    with pytest.raises(_core.InvalidParameterError, match=r"cannot lock .*\.vo2sim\.lock"):
        runguard.DirectoryLock(str(out), "predict").acquire()
    assert target.read_text() == "not vo2sim's\n"


# -- signals ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP], ids=lambda s: s.name)
def test_a_signal_stops_the_run_at_a_checkpoint_and_the_resume_ends_as_the_whole_run(tmp_path, whole, signum):
    out = tmp_path / "run"
    ck = out / "checkpoints" / "load0_trial0.json"
    proc = _start(out, quiet=False)  # the notice on the first signal is part of the progress output
    wait_for_generation(ck, 2)
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signum, stderr
    name = signal.Signals(signum).name
    assert f"vo2sim: {name}: stopping once this generation's checkpoint is written" in stderr
    assert f"stopped by {name} after a checkpoint was written; run the same command with --resume" in stderr
    assert "Traceback" not in stderr
    assert not (out / "results.json").exists()
    stopped_at = checkpoint_generation(ck)
    assert 2 <= stopped_at < GENERATIONS
    validate(json.loads(ck.read_text()), "checkpoint_cmaes")
    r = run_cli(*RUN, "--max-generations", str(GENERATIONS), "--out", str(out), "--resume")
    assert r.returncode == 0, r.stderr
    assert run_outcome(out / "results.json") == whole


def test_the_first_signal_is_noted_and_the_second_stops_at_once(capfd):
    with runguard.StopOnSignal() as stop:
        stop.check()  # nothing asked yet
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop.signum == signal.SIGTERM  # noted, the run goes on
        with pytest.raises(runguard.RunStopped, match="stopped by SIGTERM after a checkpoint") as e:
            stop.check()
        assert e.value.exit_status == 143
        with pytest.raises(runguard.RunStopped, match="stopped at once by a second SIGINT"):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)  # the handler runs in this thread at its next instruction
    assert "vo2sim: SIGTERM: stopping once" in capfd.readouterr().err
    # The handlers before the guard are back.
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert signal.getsignal(signal.SIGTERM) == signal.SIG_DFL


def test_a_signal_the_process_ignores_stays_ignored():
    """`nohup vo2sim predict ...` must survive the terminal's SIGHUP, as the user asked."""
    previous = signal.signal(signal.SIGHUP, signal.SIG_IGN)
    try:
        with runguard.StopOnSignal() as stop:
            assert signal.getsignal(signal.SIGHUP) == signal.SIG_IGN
            os.kill(os.getpid(), signal.SIGHUP)
            time.sleep(0.1)
            assert stop.signum is None
            stop.check()
        assert signal.getsignal(signal.SIGHUP) == signal.SIG_IGN
    finally:
        signal.signal(signal.SIGHUP, previous)


# -- a full disk -----------------------------------------------------------------------------------

def _checkpoints_whole(out):
    for name in os.listdir(out / "checkpoints"):
        assert not name.startswith(".vo2sim-"), f"a temporary file was left: {name}"
        doc = json.loads((out / "checkpoints" / name).read_text())
        if name == "settings.json":
            validate(doc, "run_settings")
        elif not name.endswith(".done.json"):
            validate(doc, "checkpoint_cmaes")


def _mount_tmpfs(path, size):
    path.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True,
                       text=True)
    return r.returncode == 0, r.stderr


def test_a_disk_that_fills_up_ends_the_run_with_its_checkpoints_whole_and_the_resume_ends_as_the_whole_run(
        tmp_path, whole):
    """For real, on a 64 KiB tmpfs: a checkpoint grows by about 7 kB per generation and is
    replaced through a temporary copy, so the disk fills part of the way through the run."""
    disk = tmp_path / "disk"
    mounted, why = _mount_tmpfs(disk, "64k")
    if not mounted:
        pytest.skip(f"cannot mount a tmpfs here ({why.strip()}); the injected failure below covers the code")
    try:
        out = disk / "run"
        r = run_cli(*RUN, "--max-generations", str(GENERATIONS), "--out", str(out))
        assert r.returncode == 2, r.stderr
        assert "No space left on device" in r.stderr and "run the same command with --resume" in r.stderr, r.stderr
        assert "Traceback" not in r.stderr
        assert not (out / "results.json").exists()
        _checkpoints_whole(out)
        assert 1 <= checkpoint_generation(out / "checkpoints" / "load0_trial0.json") < GENERATIONS
        subprocess.run(["mount", "-o", "remount,size=16m", str(disk)], check=True)
        r = run_cli(*RUN, "--max-generations", str(GENERATIONS), "--out", str(out), "--resume")
        assert r.returncode == 0, r.stderr
        assert run_outcome(out / "results.json") == whole
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


@pytest.mark.parametrize("code", [errno.ENOSPC, errno.EIO], ids=errno.errorcode.get)
def test_an_injected_write_failure_leaves_the_previous_checkpoint_and_the_resume_ends_as_the_whole_run(
        tmp_path, monkeypatch, code):
    """The same, in this process, with the 5th write's fsync failing as a full disk's (ENOSPC)
    or a failing one's (EIO) does."""
    import dataclasses
    from vo2sim.predict import PRESETS, predict
    s = dataclasses.replace(PRESETS["quick"], loads_W=(23.5,), trials=1, optimizer="cmaes", population_size=4,
                            num_cycles=1, start="typical", max_generations=GENERATIONS)
    quiet = open(os.devnull, "w")
    # The whole run in this process too: the command line pins its numerics, this process may not.
    predict(s, str(tmp_path / "whole"), log=quiet)
    real_fsync, calls = os.fsync, []

    def failing_fsync(fd):
        calls.append(fd)
        if len(calls) == 5:
            raise OSError(code, os.strerror(code))
        real_fsync(fd)

    out = tmp_path / "run"
    monkeypatch.setattr(os, "fsync", failing_fsync)
    with pytest.raises(runguard.RunWriteError, match=r"cannot write .*load0_trial0\.json: .*run the same command "
                                                     r"with --resume") as e:
        predict(s, str(out), log=quiet)
    assert e.value.errno == code
    monkeypatch.setattr(os, "fsync", real_fsync)
    _checkpoints_whole(out)
    assert checkpoint_generation(out / "checkpoints" / "load0_trial0.json") == 3  # settings, then generations 1-3
    predict(s, str(out), resume=True, log=quiet)
    assert run_outcome(out / "results.json") == run_outcome(tmp_path / "whole" / "results.json")


# -- nothing written outside --out -----------------------------------------------------------------

def test_a_run_writes_only_under_its_out(tmp_path):
    """A run with its report, started in a folder of its own with its own home and temporary
    folder: every file it leaves is under --out, but for matplotlib's font cache (the library's,
    in MPLCONFIGDIR)."""
    cwd, home, tmp, mpl = (tmp_path / n for n in ("cwd", "home", "tmp", "mpl"))
    for d in (cwd, home, tmp, mpl):
        d.mkdir()
    env = {**os.environ, "HOME": str(home), "TMPDIR": str(tmp), "MPLCONFIGDIR": str(mpl)}
    r = subprocess.run([sys.executable, "-m", "vo2sim", *[a for a in RUN if a != "--no-report"],
                        "--max-generations", "1", "--out", "run"], capture_output=True, text=True, cwd=cwd, env=env)
    assert r.returncode == 0, r.stderr
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file())
    assert "cwd/run/report.html" in written and "cwd/run/results.json" in written
    outside = [w for w in written if not (w.startswith("cwd/run/") or w.startswith("mpl/"))]
    assert outside == []


# -- a long soak -----------------------------------------------------------------------------------

@pytest.mark.slow
def test_thousands_of_simulations_in_one_process_keep_its_memory_flat_and_its_results_a_fresh_processs():
    """1,500 simulations of varied parameter sets through one batch evaluator (the search's and a
    Dask worker's path, vo2sim.evaluate): the resident memory grows by less than 1 MiB from the
    fifth batch to the last (under 0.9 kB per simulation; the CPodes leak LeakSanitizer found
    took 485 kB per one-cycle simulation), and the last batch's numbers are a fresh process's, bit
    for bit."""
    script = [sys.executable, str(ROOT / "scripts" / "benchmarks" / "soak.py"), "--batches", "25", "--batch-size", "60"]
    long = json.loads(subprocess.run(script, capture_output=True, text=True, check=True).stdout)
    fresh = json.loads(subprocess.run([*script, "--only-last"], capture_output=True, text=True, check=True).stdout)
    assert long["simulations"] == 1500 and fresh["simulations"] == 60
    rss = long["rss_MiB"]
    assert rss[-1] - rss[4] < 1.0, f"resident memory grew from {rss[4]:.2f} to {rss[-1]:.2f} MiB: {rss}"
    assert long["last"] == fresh["last"]
