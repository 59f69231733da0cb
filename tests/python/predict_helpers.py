"""What the prediction tests share (tests/python/test_predict*.py): the tiny settings, a tiny
run with its report, a tiny command line, and the schema check."""
import os

import pytest

from vo2sim.predict import PredictSettings, predict
from vo2sim.reports.report import write_report


TINY = PredictSettings(loads_W=(0.0, 23.5), trials=2, optimizer="cmaes", population_size=4, max_generations=2,
                       num_cycles=1, start="typical", sigma0=0.05)


def validate(doc, schema="predict_results"):
    """A document against its published schema (vo2sim/schemas/, checked by jsonschema):
    DataFileError naming the key that does not fit."""
    from vo2sim import jsonfile
    jsonfile.validate(doc, schema, "the written document")


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("predict")
    doc = predict(TINY, str(out), log=open(os.devnull, "w"))
    write_report(doc, str(out))  # the pipeline returns, the caller writes
    return out, doc


TINY_CLI = ["predict", "--preset", "quick", "--loads", "23.5", "--trials", "1", "--optimizer", "cmaes", "--population-size", "4",
            "--cycles", "1", "--start", "typical", "--no-report", "--quiet"]
