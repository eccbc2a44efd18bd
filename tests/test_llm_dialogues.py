"""The shipped dialogues: up to date with the current prompts and the shipped controllers, truthful
about who answered, and replayable through the CLI."""
import ast
import json

import pytest

from torchrl_rlingua.llm.prompts import build_prompts
from conftest import load_repo_script

_dialogue_tool = load_repo_script("tools/record_dialogues.py")
DIALOGUES_DIR, RESPONDER = _dialogue_tool.DIALOGUES_DIR, _dialogue_tool.RESPONDER
shipped_controller_code = _dialogue_tool.shipped_controller_code
from torchrl_rlingua.llm.tasks import load_task

TASKS = ["PandaReach", "PandaPush", "PandaPickAndPlace", "PandaSlide", "PandaStack",
         "FetchReach", "FetchPush", "FetchPickAndPlace", "FetchSlide"]
FETCH_TASKS = [t for t in TASKS if t.startswith("Fetch")]
STALE = "stale dialogue: rerun `python tools/record_dialogues.py`"


def _load(task):
    return json.loads((DIALOGUES_DIR / f"{task}.json").read_text())


@pytest.mark.parametrize("task", TASKS)
def test_dialogue_is_up_to_date_and_truthful(task):
    d = _load(task)
    assert d["task"] == task and d["responder"] == RESPONDER
    assert all(e["responder"] == RESPONDER and e["model"].startswith("none") for e in d["exchanges"])
    stages = [e["stage"] for e in d["exchanges"]]
    assert stages[:2] == ["task_description", "code_guidelines"]
    assert len([s for s in stages if s.startswith("feedback_")]) <= 2
    # final code == the shipped controller
    assert ast.dump(ast.parse(d["final_code"])) == ast.dump(ast.parse(shipped_controller_code(task))), STALE
    assert d["final_round"] == len(d["rounds"]) - 1
    # the prompts in the record are the current prompts
    ps = build_prompts(load_task(task))
    first = d["exchanges"][0]["messages"]
    assert first == ps.messages_stage1(), STALE
    assert d["exchanges"][1]["messages"][-1]["content"] == ps.stage2, STALE


def test_cli_replays_a_dialogue_with_a_feedback_round(tmp_path, capsys):
    from torchrl_rlingua.cli import main

    rc = main(["synthesize", "PandaPush", "--replay", str(DIALOGUES_DIR), "--out", str(tmp_path), "--episodes", "3"])
    assert rc == 0
    code = (tmp_path / "controller.py").read_text()
    assert "# rlingua-task: PandaPush" in code
    assert ast.dump(ast.parse(code)) == ast.dump(ast.parse(shipped_controller_code("PandaPush")))
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert [r["round"] for r in summary["rounds"]] == [0, 1]
    transcript = json.loads((tmp_path / "transcript.json").read_text())
    assert transcript["exchanges"][-1]["stage"] == "feedback_1"
    assert "round 0: success" in capsys.readouterr().out
    # the written file loads (sandboxed) for training
    from torchrl_rlingua.llm import load_controller_file

    fn = load_controller_file(tmp_path / "controller.py")
    assert fn.input_names == ("gripper_position", "object_position", "target_position")


def test_cli_prompt_and_tasks(capsys):
    from torchrl_rlingua.cli import main

    assert main(["tasks"]) == 0
    assert "PandaStack" in capsys.readouterr().out
    assert main(["prompt", "RLBenchPushButton", "--stage", "2"]) == 0
    out = capsys.readouterr().out
    assert "P-9" in out and "get_action(" in out


@pytest.mark.parametrize("task", FETCH_TASKS)
def test_fetch_dialogue_starts_from_the_shipped_draft(task):
    """The first code reply of a Fetch dialogue is the task's ``"draft"`` controller variant, and the
    automatic feedback on it was written for success at the final step."""
    from torchrl_rlingua.llm.extract import extract_code

    d = _load(task)
    first = next(e for e in d["exchanges"] if e["stage"] == "code_guidelines")
    assert ast.dump(ast.parse(extract_code(first["response"]))) == \
        ast.dump(ast.parse(_dialogue_tool.draft_controller_code(task))), STALE
    assert d["rounds"][0]["success_rate"] < d["rounds"][-1]["success_rate"]
    feedback = next(e for e in d["exchanges"] if e["stage"] == "feedback_1")["messages"][-1]["content"]
    assert "only if the goal is met at its last step" in feedback


def test_cli_replays_a_fetch_dialogue(tmp_path):
    from torchrl_rlingua.cli import main

    rc = main(["synthesize", "FetchPush", "--replay", str(DIALOGUES_DIR), "--out", str(tmp_path), "--episodes", "3"])
    assert rc == 0
    code = (tmp_path / "controller.py").read_text()
    assert "# rlingua-task: FetchPush" in code
    assert ast.dump(ast.parse(code)) == ast.dump(ast.parse(shipped_controller_code("FetchPush")))
