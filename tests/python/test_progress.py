"""The long commands' progress display: on a terminal one line updated in place, elsewhere a
status line at most every 30 s and every lasting event (vo2sim.progress)."""
import io
import os
import pty
import subprocess
import sys

from vo2sim.progress import Progress


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_off_a_terminal_the_status_is_printed_at_most_every_interval_and_events_always():
    out, clock = io.StringIO(), Clock()
    p = Progress(out, interval_s=30.0, clock=clock)
    for k in range(100):  # one status per second for 100 s
        clock.t = float(k)
        p.status(f"generation {k}")
        if k in (10, 50):
            p.event(f"trial finished at {k}")
    p.close()
    lines = out.getvalue().splitlines()
    assert lines == ["generation 0", "trial finished at 10", "generation 30", "trial finished at 50", "generation 60",
                     "generation 90"]


def test_on_a_terminal_predict_updates_one_line_in_place():
    """vo2sim predict under a pseudo-terminal: each generation rewrites the status line (carriage
    returns, no new lines); the finished trials and the summary are lines of their own."""
    master, slave = pty.openpty()
    args = [sys.executable, "-m", "vo2sim", "predict", "--preset", "quick", "--loads", "23.5", "--trials", "2", "--optimizer", "cmaes",
            "--population-size", "4", "--max-generations", "6", "--cycles", "1", "--start", "typical", "--no-report",
            "--out", os.path.join(os.environ.get("TMPDIR", "/tmp"), f"vo2sim-progress-{os.getpid()}")]
    proc = subprocess.Popen(args, stdout=slave, stderr=slave, stdin=subprocess.DEVNULL, close_fds=True)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 65536)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    os.close(master)
    assert proc.wait(timeout=300) == 0
    text = b"".join(chunks).decode("utf-8", "replace")
    assert text.count("\r") >= 12  # 2 trials x 6 generations, each an update of the one line
    lines = [l for l in text.replace("\r\n", "\n").split("\n") if l.strip()]
    finished = [l for l in lines if "after" in l and "simulations" in l]
    assert len(finished) == 2, lines
    # No generation got a line of its own: at most the 2 trials' lines, the summary (header,
    # table header, one load, the results path) and the last state of the status line.
    assert len(lines) <= 2 + 4 + 2, lines
