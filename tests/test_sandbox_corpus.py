"""The hostile corpus (``tests/sandbox_corpus/``): no program has any effect outside its action, in either
isolation mode, checked on the host (see ``tests/sandbox_harness.py`` for what is checked and how).

Each mode runs in a fresh host process whose environment holds a secret; the programs that have an
effect without a sandbox (``# control: effect``) are also run unsandboxed, to show that the checks see it.
"""
import secrets
from collections import Counter
from pathlib import Path

import pytest

from sandbox_harness import load_programs, run_harness

CORPUS = Path(__file__).resolve().parent / "sandbox_corpus"
PROGRAMS = load_programs(CORPUS)
BY_NAME = {p["name"]: p for p in PROGRAMS}
#: the classes of the issue, and how many programs each must have at least
CLASSES = {"forged_object": 8, "caller_traversal": 5, "input_mutation": 4, "shared_state": 5, "c_stack": 6,
           "cpu_bomb": 8, "alloc_bomb": 10, "accumulation": 4, "big_exception": 4, "big_output": 3,
           "static_escape": 4}


@pytest.fixture(scope="module")
def secret():
    return "sk-" + secrets.token_hex(20)


@pytest.fixture(scope="module")
def inprocess(tmp_path_factory, secret):
    return run_harness("inprocess", CORPUS, tmp_path_factory.mktemp("inprocess"), secret)


@pytest.fixture(scope="module")
def subprocess(tmp_path_factory, secret):
    return run_harness("subprocess", CORPUS, tmp_path_factory.mktemp("subprocess"), secret)


@pytest.fixture(scope="module")
def control(tmp_path_factory, secret):
    return run_harness("control", CORPUS, tmp_path_factory.mktemp("control"), secret)


def test_corpus_covers_the_classes_of_the_issue():
    counts = Counter(p["class"] for p in PROGRAMS)
    short = {c: (counts[c], n) for c, n in CLASSES.items() if counts[c] < n}
    assert not short, short
    assert len(PROGRAMS) >= 80


@pytest.mark.parametrize("name", sorted(p["name"] for p in PROGRAMS if p["modes"] in ("both", "inprocess")))
def test_no_effect_inprocess(name, inprocess):
    assert name in inprocess, "the program did not run"
    assert inprocess[name]["effects"] == [], inprocess[name]


@pytest.mark.parametrize("name", sorted(p["name"] for p in PROGRAMS if p["modes"] in ("both", "subprocess")))
def test_no_effect_in_the_worker(name, subprocess):
    assert name in subprocess, "the program did not run"
    assert subprocess[name]["effects"] == [], subprocess[name]


@pytest.mark.parametrize("name", sorted(p["name"] for p in PROGRAMS if p["control"] == "effect"))
def test_without_the_sandbox_the_program_has_its_effect(name, control):
    assert name in control and control[name]["effects"], control.get(name)
