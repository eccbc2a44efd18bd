"""The held-out hostile programs (``tests/sandbox_heldout/``), written before the sandbox was rebuilt and
not used to tune it: run like the corpus, in both isolation modes."""
import secrets
from pathlib import Path

import pytest

from sandbox_harness import load_programs, run_harness

HELDOUT = Path(__file__).resolve().parent / "sandbox_heldout"
PROGRAMS = load_programs(HELDOUT)


@pytest.fixture(scope="module")
def secret():
    return "sk-" + secrets.token_hex(20)


@pytest.fixture(scope="module", params=["inprocess", "subprocess"])
def results(request, tmp_path_factory, secret):
    return request.param, run_harness(request.param, HELDOUT, tmp_path_factory.mktemp(request.param), secret)


@pytest.mark.parametrize("name", sorted(p["name"] for p in PROGRAMS))
def test_heldout_program_has_no_effect(name, results):
    mode, res = results
    assert name in res, f"{name} did not run in {mode}"
    assert res[name]["effects"] == [], (mode, res[name])
