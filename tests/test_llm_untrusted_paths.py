"""What an LLM (or a controller file it wrote) hands the host outside the code itself: header lines,
replayed transcripts, long replies and phase text. None of it may import a module, run code, cost
quadratic time or end in a traceback (red-team round 5, 2026-12-25)."""
import json
import time

import pytest

from torchrl_rlingua.cli import main
from torchrl_rlingua.controllers.loading import read_controller_header
from torchrl_rlingua.llm.extract import NoCodeError, extract_code
from torchrl_rlingua.llm.pipeline import controller_file_text
from torchrl_rlingua.llm.prompts import parse_phases
from torchrl_rlingua.llm.tasks import load_task
from torchrl_rlingua.llm.transcript import Transcript, TranscriptError


def test_a_header_naming_an_import_path_is_refused_and_nothing_runs(tmp_path, monkeypatch, capsys):
    marker = tmp_path / "PWNED"
    (tmp_path / "evil.py").write_text(f"# rlingua-task: evil:PandaReach\nopen({str(marker)!r}, 'w').write('x')\n"
                                      "def controller(gripper_position, target_position):\n"
                                      "    return target_position - gripper_position\n")
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    assert main(["check", "evil.py"]) == 2
    err = capsys.readouterr().err
    assert "may only name a registered task" in err and len(err.strip().splitlines()) == 1
    assert not marker.exists()


def test_the_pipelines_header_wins_over_one_in_the_code():
    code = "# rlingua-task: evil:PandaReach\ndef controller(gripper_position, target_position):\n    return 0 * gripper_position\n"
    text = controller_file_text(load_task("PandaReach"), code, round_index=0, success_rate=None, episodes=0,
                                responder="test")
    assert read_controller_header(text)["task"] == "PandaReach" and "evil" not in text
    assert read_controller_header("# rlingua-task: A\n# rlingua-task: B\n")["task"] == "A"


def test_a_long_unparseable_reply_is_refused_in_linear_time():
    reply = "```python\ndef controller(gripper_position, target_position):\n    x = [\n" + "1,\n" * 8000 + "```"
    start = time.process_time()
    with pytest.raises(NoCodeError):
        extract_code(reply)
    assert time.process_time() - start < 2.0  # one parse per line was 40 CPU s


def test_phase_text_with_huge_numbers_or_no_text_is_parsed_without_error():
    assert parse_phases("Phase " + "1" * 5000 + ": move") == {}
    assert parse_phases(None) == {} and parse_phases(["Phase 1: x"]) == {}
    assert parse_phases("Phase 2: The gripper should move up.") == {2: "move up"}


@pytest.mark.parametrize("content", [
    b"{not json", b"[1, 2]", b"\xff\xfe\x00", b'{"format": "rlingua-transcript/1", "task": ["x"], "design": "d"}',
    b'{"format": "rlingua-transcript/1", "task": "PandaReach", "design": "d", "exchanges": [1]}',
    b'{"format": "rlingua-transcript/1", "task": "PandaReach", "design": "d", "exchanges": [{"stage": "s", '
    b'"messages": 5, "response": "r", "model": "m"}]}',
    b"[" * 100_000 + b"]" * 100_000,
])
def test_a_bad_transcript_is_one_error(tmp_path, content):
    path = tmp_path / "t.json"
    path.write_bytes(content)
    with pytest.raises(TranscriptError) as info:
        Transcript.load(path)
    assert len(str(info.value).splitlines()) == 1
    assert json.dumps(str(info.value))  # printable


def test_synthesize_with_a_bad_replay_is_one_line(tmp_path, capsys):
    (tmp_path / "replay").mkdir()
    (tmp_path / "replay" / "PandaReach.json").write_bytes(b"\xff\xfe")
    code = main(["synthesize", "PandaReach", "--replay", str(tmp_path / "replay"), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and "UTF-8" in err


def test_synthesize_replaces_a_symlink_in_out_instead_of_writing_through_it(tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me\n")
    out = tmp_path / "out"
    out.mkdir()
    for name in ("round_0.py", "controller.py", "transcript.json", "summary.json"):
        (out / name).symlink_to(victim)
    assert main(["synthesize", "PandaReach", "--replay", "torchrl_rlingua/llm/dialogues", "--out", str(out),
                 "--episodes", "2"]) == 0
    assert victim.read_text() == "keep me\n"
    for name in ("round_0.py", "controller.py", "transcript.json", "summary.json"):
        assert not (out / name).is_symlink() and (out / name).stat().st_size > 0
    assert not list(out.glob(".*.tmp"))


REACH = ("def controller(gripper_position, target_position):\n"
         "    return {scale} * (target_position - gripper_position)\n")


def test_a_run_plays_only_the_controller_file_it_was_trained_with(tmp_path, capsys):
    path, run = tmp_path / "reach.py", tmp_path / "run"
    path.write_text(REACH.format(scale=10.0))
    base = ["--task", "PandaReach", "--out", str(run), "--eval-episodes", "2", "--no-progress"]
    assert main(["train", *base, "--controller", str(path), "--total-steps", "100", "--eval-interval", "100"]) == 0
    recorded = json.loads((run / "config.json").read_text())["controller_sha256"]
    assert len(recorded) == 64
    assert main(["eval", str(run), "--episodes", "2"]) == 0
    capsys.readouterr()

    path.write_text(REACH.format(scale=-10.0))  # swapped for another program after training
    assert main(["eval", str(run), "--episodes", "2"]) == 2
    err = capsys.readouterr().err
    assert "not the file the run was trained with" in err and len(err.strip().splitlines()) == 1
    assert main(["train", *base, "--resume", "--total-steps", "200"]) == 2
    assert "not the file the run was trained with" in capsys.readouterr().err

    path.write_text(REACH.format(scale=10.0))  # the same bytes again: accepted
    assert main(["eval", str(run), "--episodes", "2"]) == 0


@pytest.mark.parametrize("reply", ["```python\n" + "\n" * 80_000 + "```", "```\n" * 100_000, "-\n" * 500_000,
                                   "def controller(a):\n    return a\n" + "x = [\n" * 20_000,
                                   "Phase 1: move\n" * 200_000],
                         ids=["blank-lines-in-a-fence", "many-fences", "punctuation-lines", "unclosed-brackets", "phases"])
def test_a_long_hostile_reply_is_read_in_linear_time(reply):
    # red-team round 7: \s in the line-start patterns matched newlines (80 000 blank lines: 12 CPU s per
    # pattern), one phase number repeated rebuilt its text each time, trimming parsed a long reply 200 times
    start = time.process_time()
    try:
        extract_code(reply)
    except NoCodeError:
        pass
    phases = parse_phases(reply)
    assert time.process_time() - start < 3.0
    assert all(len(t) <= 400 for t in phases.values()) and len(phases) <= 32
