"""Transcripts and strict replay: a recorded dialogue replays to the same controller; a prompt that
is not in the record is an error naming the task and the stage."""
import json

import pytest

from torchrl_rlingua.llm.clients import ReplayClient, ReplayMissError, ScriptedClient
from torchrl_rlingua.llm.pipeline import synthesize
from torchrl_rlingua.llm.transcript import Transcript

F = "```"
BROKEN = f"{F}python\ndef controller(gripper_position, target_position):\n    return -(target_position - gripper_position)\n{F}"
FIXED = f"Revised:\n{F}python\ndef controller(gripper_position, target_position):\n    return target_position - gripper_position\n{F}"
REPLIES = ["Phase 1: The gripper should move to the target.", BROKEN, FIXED]
QUIET = dict(echo=lambda s: None, episodes=3)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec")
    result = synthesize("PandaReach", ScriptedClient(list(REPLIES), model="m1", responder="test script"),
                        feedback="auto", rounds=2, out_dir=out, **QUIET)
    return out, result


def test_transcript_records_every_exchange(recorded):
    out, result = recorded
    data = json.loads((out / "transcript.json").read_text())
    assert data["format"] == "rlingua-transcript/1" and data["task"] == "PandaReach"
    assert [e["stage"] for e in data["exchanges"]] == ["task_description", "code_guidelines", "feedback_1"]
    for e, reply in zip(data["exchanges"], REPLIES):
        assert e["response"] == reply and e["model"] == "m1" and e["responder"] == "test script"
        assert e["timestamp"] and isinstance(e["params"], dict)
        assert e["messages"][-1]["role"] == "user"
    assert data["exchanges"][0]["messages"][0]["role"] == "system"
    assert "FEEDBACK (round 1)" in data["exchanges"][2]["messages"][-1]["content"]
    assert [r["round"] for r in data["rounds"]] == [0, 1]
    assert data["final_round"] == 1 and "target_position - gripper_position" in data["final_code"]
    for f in ("controller.py", "round_0.py", "round_1.py", "summary.json", "summary.txt"):
        assert (out / f).is_file()


@pytest.mark.parametrize("feedback", ["replay", "auto"])
def test_replay_round_trip(recorded, feedback, tmp_path):
    out, first = recorded
    again = synthesize("PandaReach", ReplayClient(out / "transcript.json"), feedback=feedback, rounds=2,
                       out_dir=tmp_path, **QUIET)
    assert again.code == first.code
    assert [r.success_rate for r in again.rounds] == [r.success_rate for r in first.rounds]
    a = [(e.stage, e.messages, e.response) for e in again.transcript.exchanges]
    b = [(e.stage, e.messages, e.response) for e in first.transcript.exchanges]
    assert a == b
    assert again.transcript.exchanges[0].responder.startswith("replay of: test script")


def test_replay_miss_names_task_and_stage_stage1(recorded, tmp_path):
    out, _ = recorded
    task_file = tmp_path / "reach.toml"
    task_file.write_text('task = "PandaReach"\ninputs = ["gripper_position", "target_position"]\n'
                         '[description]\ntext = "Touch the target with the gripper."\n')
    from torchrl_rlingua.llm.tasks import load_task

    with pytest.raises(ReplayMissError) as info:
        synthesize(load_task("PandaReach", task_file=task_file), ReplayClient(out / "transcript.json"), **QUIET)
    err = info.value
    assert err.task == "PandaReach" and err.stage == "task_description"
    assert "PandaReach" in str(err) and "task_description" in str(err) and "line" in str(err)


def test_replay_miss_at_a_later_stage(recorded, tmp_path):
    out, _ = recorded
    t = Transcript.load(out / "transcript.json")
    t.exchanges[1].messages[-1]["content"] += "\n8. An extra rule that the current prompts do not have."
    with pytest.raises(ReplayMissError) as info:
        synthesize("PandaReach", ReplayClient([t]), **QUIET)
    assert info.value.stage == "code_guidelines"


def test_replay_miss_in_auto_feedback_when_feedback_differs(recorded):
    out, _ = recorded
    # with fewer episodes the automatic feedback text differs from the recorded one: strict miss, no fallback
    with pytest.raises(ReplayMissError) as info:
        synthesize("PandaReach", ReplayClient(out / "transcript.json"), feedback="auto",
                   echo=lambda s: None, episodes=2)
    assert info.value.stage == "feedback_1"


def test_replay_unknown_task(recorded):
    out, _ = recorded
    client = ReplayClient(out / "transcript.json")
    with pytest.raises(ReplayMissError, match="no recorded dialogue"):
        client.complete([{"role": "user", "content": "hi"}], task="PandaPush", stage="task_description")


def test_no_usable_code_after_repairs_is_a_clear_error(tmp_path):
    from torchrl_rlingua.llm.pipeline import NoUsableCodeError

    replies = ["Phase 1: The gripper should move to the target.", "I would move the gripper to the target.",
               f"{F}python\nimport os\ndef controller(gripper_position):\n    return os\n{F}"]
    with pytest.raises(NoUsableCodeError) as info:
        synthesize("PandaReach", ScriptedClient(replies), max_repairs=1, out_dir=tmp_path, **QUIET)
    assert info.value.stage == "code_guidelines" and "forbidden-import" in info.value.problem
    data = json.loads((tmp_path / "transcript.json").read_text())
    assert [e["stage"] for e in data["exchanges"]] == ["task_description", "code_guidelines", "code_guidelines/repair_1"]
    assert "could not be used" in data["exchanges"][2]["messages"][-1]["content"]
