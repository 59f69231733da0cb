"""The README opens with the two commands, and .ci/run runs the test one."""
import pathlib
import subprocess

from conftest import ROOT


def test_readme_starts_with_the_two_commands():
    text = (ROOT / "README.md").read_text()
    blocks = [b.split("```")[0].strip() for b in text.split("```sh\n")[1:3]]
    assert blocks[0].startswith("sh scripts/install.sh && ")
    assert blocks[1] == "sh scripts/install.sh && sh scripts/test.sh"
    # Nothing but the title and one-line description comes before them.
    assert text.index("```sh") < 1200


def test_ci_runs_the_readme_test_command():
    out = subprocess.run(["sed", "-n", "/<!-- test-command -->/{n;n;p;q}", str(ROOT / "README.md")],
                         capture_output=True, text=True, check=True).stdout.strip()
    assert out == "sh scripts/install.sh && sh scripts/test.sh"
    assert "README.md" in (ROOT / ".ci" / "run").read_text()


def test_no_source_depends_on_the_reference_folder():
    """The project stands on its own: no source of the package, the C++ library, the scripts or
    the tests names the read-only reference folder beside it (gait2392 comes from --osim or
    $VO2SIM_GAIT2392_OSIM, the maintainers' reference folder from --reference or
    $VO2SIM_REFERENCE_DIR)."""
    found = []
    for folder in ("bindings", "plugin", "scripts", "tests"):
        for p in (ROOT / folder).rglob("*"):
            if p == pathlib.Path(__file__).resolve():
                continue  # this test names what it looks for
            if p.suffix in (".py", ".cpp", ".h", ".txt", ".cmake", ".sh") and p.is_file():
                text = p.read_text(encoding="utf-8", errors="replace")
                if "../shared" in text or "shared/reference" in text or '"shared", "reference"' in text:
                    found.append(str(p.relative_to(ROOT)))
    assert found == []


def test_the_suites_tiers_mark_what_each_test_calls():
    """conftest.py marks a test external or cluster from what it (or a fixture it uses) calls:
    OpenSim's and Chromium's checks are external, the Dask runs cluster, and the rest neither."""
    import sys

    def collected(marks):
        r = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-m", marks,
                            "tests/python/test_knee_task.py", "tests/python/test_predict.py",
                            "tests/python/test_predict_cluster.py"],
                           capture_output=True, text=True, cwd=ROOT)
        return {line.split("::")[1].split("[")[0] for line in r.stdout.splitlines() if "::" in line}
    external, cluster = collected("external"), collected("cluster")
    assert {"test_cli_bench_runs_the_opensim_baseline", "test_every_report_image_loads_in_headless_chromium"} <= external
    assert {"test_a_two_worker_dask_cluster_gives_the_local_result",
            "test_a_cluster_that_goes_away_ends_the_run_with_a_clear_message_and_a_resumable_run"} <= cluster
    assert "test_results_are_schema_valid_and_consistent" not in external | cluster
    assert not external & cluster
