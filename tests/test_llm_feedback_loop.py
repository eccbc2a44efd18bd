"""The automatic feedback loop repairs a deliberately broken PandaReach controller within two rounds.

The "LLM" here is scripted, but it only changes the code when the automatic feedback says what is
wrong (wrong direction / too slow), so the test fails if the feedback does not diagnose the problem.
"""
import re

from torchrl_rlingua.llm.clients import ScriptedClient
from torchrl_rlingua.llm.pipeline import synthesize

F = "```"
TEMPLATE = f"{F}python\nGAIN = {{gain}}\n\ndef controller(gripper_position, target_position):\n" \
           f"    return GAIN * (target_position - gripper_position)\n{F}"


class FeedbackReadingLLM:
    def __init__(self):
        self.gain = -0.02          # broken twice: wrong direction and far too slow
        self.reasons = []

    def __call__(self, messages, task, stage):
        if stage == "task_description":
            return "Phase 1: The gripper should move to the target."
        if stage.startswith("feedback_"):
            fb = messages[-1]["content"]
            if "wrong direction" in fb:
                self.gain = -self.gain
                self.reasons.append("direction")
            elif "too slow" in fb:
                self.gain = self.gain * 50
                self.reasons.append("speed")
            else:
                self.reasons.append("nothing actionable")
        return TEMPLATE.format(gain=self.gain)


def test_auto_feedback_repairs_broken_reach_within_two_rounds(tmp_path):
    llm = FeedbackReadingLLM()
    result = synthesize("PandaReach", ScriptedClient(llm), feedback="auto", rounds=2, episodes=10,
                        out_dir=tmp_path, echo=lambda s: None)
    rates = [r.success_rate for r in result.rounds]
    assert rates[0] < 0.2
    assert max(rates) >= 0.95 and len(rates) <= 3
    assert llm.reasons == ["direction", "speed"]
    assert result.best.round_index == len(rates) - 1
    assert "GAIN = 1.0" in (tmp_path / "controller.py").read_text()
    fb1 = result.transcript.exchanges[2].messages[-1]["content"]
    assert re.search(r"succeeded in 0 of 10 episodes", fb1) and "farther from the target than it started" in fb1


def test_auto_feedback_reports_crashes_with_the_line():
    from torchrl_rlingua.llm.evaluation import evaluate_candidate
    from torchrl_rlingua.llm.feedback import auto_feedback
    from torchrl_rlingua.llm import compile_controller
    from torchrl_rlingua.llm.tasks import load_task

    src = ("def controller(gripper_position, target_position):\n"
           "    d = target_position - gripper_position\n"
           "    return d[5]\n")
    task = load_task("PandaReach")
    fn = compile_controller(src, inputs=task.inputs)
    res = evaluate_candidate(task, fn, code=src, episodes=2)
    text = auto_feedback(task, res)
    assert "crashed" in text and "IndexError" in text and "line 3" in text and "d[5]" in text


def test_auto_feedback_names_the_phase_where_episodes_stall():
    from torchrl_rlingua.llm import compile_controller
    from torchrl_rlingua.llm.evaluation import evaluate_candidate
    from torchrl_rlingua.llm.feedback import auto_feedback
    from torchrl_rlingua.llm.prompts import parse_phases
    from torchrl_rlingua.llm.tasks import load_task

    # goes above the cube (phase 1), then waits there forever instead of descending (phase 2)
    src = ("def controller(gripper_position, object_position, target_position):\n"
           "    global phase\n"
           "    above = object_position + np.array([0.0, 0.0, 0.05])\n"
           "    if np.linalg.norm(above - gripper_position) > 0.01:\n"
           "        phase = 1\n"
           "        return np.array([*(above - gripper_position), 0.2])\n"
           "    phase = 2\n"
           "    return np.zeros(4)\n")
    task = load_task("PandaPickAndPlace")
    res = evaluate_candidate(task, compile_controller(src, inputs=task.inputs), code=src, episodes=3)
    phases = parse_phases("Phase 1: The gripper should move above the object.\n"
                          "Phase 2: The gripper should move to the object.")
    text = auto_feedback(task, res, phases)
    assert res.analysis["last_phases"] == {"2": 3}
    assert "still in phase 2 (move to the object) in 3" in text
    assert "stood still" in text and "never moved at all" in text


def test_interactive_feedback(tmp_path):
    seen = []

    def interact(prompt):
        seen.append(prompt)
        return "auto" if len(seen) == 1 else None   # send the suggestion once, then accept

    llm = FeedbackReadingLLM()
    result = synthesize("PandaReach", ScriptedClient(llm), feedback="interactive", interact=interact, rounds=2,
                        episodes=4, echo=lambda s: None)
    assert len(seen) == 2 and "Suggested feedback" in seen[0] and "round 0: PandaReach" in seen[0]
    assert len(result.rounds) == 2 and result.stopped_because == "no feedback given for round 2"
    assert "wrong direction" in result.transcript.exchanges[2].messages[-1]["content"]
