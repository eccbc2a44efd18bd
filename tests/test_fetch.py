"""gymnasium-robotics Fetch tasks as registered tasks: layouts against the simulator, the TorchRL env
(float32, no termination, 50 steps), final-step success, the shipped controllers and their drafts,
the CLI.

Controller rates: the first ``n`` episodes of an evaluation are exactly the first ``n`` episodes
of the 100-episode run in the module docstring (same seeds, same env), so on the machine that
measured them these checks are deterministic; the tolerance ``max(0.1, 3 * sqrt(p (1 - p) / n))``
(three binomial standard errors, at least one failure in ten) covers MuJoCo floating point on
another platform and still fails for a broken controller.
"""
from __future__ import annotations

import functools
import importlib
import json
import math

import numpy as np
import pytest
import torch

from torchrl_rlingua.controllers.evaluate import evaluate_controller
from torchrl_rlingua.controllers.loading import load_task_controller
from torchrl_rlingua.envs.fetch import CONTROL_DT, FETCH_TABLE_HEIGHT, FETCH_TASKS
from torchrl_rlingua.tasks import get_task, task_names

MODULES = {"FetchReach": "reach", "FetchPush": "push", "FetchPickAndPlace": "pick_and_place", "FetchSlide": "slide"}
#: 100-episode final-step success (seeds 0..99) from each module's docstring
MEASURED_RATE = {"FetchReach": 1.00, "FetchPush": 1.00, "FetchPickAndPlace": 1.00, "FetchSlide": 0.64}
DRAFT_RATE = {"FetchReach": 0.76, "FetchPush": 0.23, "FetchPickAndPlace": 0.64, "FetchSlide": 0.03}
EPISODES = {"FetchReach": 10, "FetchPush": 10, "FetchPickAndPlace": 10, "FetchSlide": 20}


def tolerance(rate: float, episodes: int) -> float:
    return max(0.1, 3.0 * math.sqrt(rate * (1.0 - rate) / episodes))


def test_the_four_fetch_tasks_are_registered():
    assert task_names("fetch") == list(FETCH_TASKS)
    for name in FETCH_TASKS:
        spec = get_task(f"{name}-v4")  # the gymnasium id finds the task
        assert spec.name == name and spec.family == "fetch"
        assert spec.success_at == "final" and spec.terminates_on_success is False
        assert spec.success_key == "is_success" and spec.goal.threshold == 0.05
        assert spec.table_height == FETCH_TABLE_HEIGHT == 0.4
        assert spec.controller_variants == ("polished", "draft") and spec.prompt_task == name
        assert [(f.name, f.size, f.scale) for f in spec.actions.fields] == [
            ("gripper_displacement", 3, 0.05), ("gripper_command", 1, 1.0)]
    assert get_task("reach").name == "PandaReach"  # the short names stay panda's
    assert "gripper_fingers" in get_task("FetchPickAndPlace").observations.names
    assert "gripper_fingers" not in get_task("FetchPush").observations.names  # locked fingers: left out


@pytest.mark.parametrize("task", ["FetchReach", "FetchPickAndPlace", "FetchSlide"])
def test_layout_slices_decode_the_simulators_quantities(task):
    from gymnasium_robotics.utils import mujoco_utils as mu
    from gymnasium_robotics.utils import rotations

    spec = get_task(task)
    env = spec.gym_env()
    layout = spec.observations
    rng = np.random.default_rng(0)
    try:
        obs, _ = env.reset(seed=3)
        u = env.unwrapped
        m, d = u.model, u.data
        assert u.n_substeps * m.opt.timestep == pytest.approx(CONTROL_DT)
        for _ in range(6):
            x = layout.extract_numpy(obs)
            grip = mu.get_site_xpos(m, d, "robot0:grip")
            grip_v = mu.get_site_xvelp(m, d, "robot0:grip") * CONTROL_DT
            np.testing.assert_allclose(x["gripper_position"], grip, atol=1e-9)
            np.testing.assert_allclose(x["gripper_velocity"], grip_v, atol=1e-9)
            np.testing.assert_allclose(x["target_position"], u.goal, atol=1e-12)
            if "object_position" in x:
                obj = mu.get_site_xpos(m, d, "object0")
                np.testing.assert_allclose(x["object_position"], obj, atol=1e-9)
                np.testing.assert_allclose(x["object_relative_position"], obj - grip, atol=1e-9)
                np.testing.assert_allclose(x["object_orientation"],
                                           rotations.mat2euler(mu.get_site_xmat(m, d, "object0")), atol=1e-9)
                np.testing.assert_allclose(x["object_relative_velocity"],
                                           mu.get_site_xvelp(m, d, "object0") * CONTROL_DT - grip_v, atol=1e-9)
                np.testing.assert_allclose(x["object_angular_velocity"],
                                           mu.get_site_xvelr(m, d, "object0") * CONTROL_DT, atol=1e-9)
            if "gripper_fingers" in x:
                joints = ["robot0:r_gripper_finger_joint", "robot0:l_gripper_finger_joint"]
                np.testing.assert_allclose(x["gripper_fingers"], [mu.get_joint_qpos(m, d, j)[0] for j in joints],
                                           atol=1e-12)
                np.testing.assert_allclose(x["gripper_finger_velocities"],
                                           [mu.get_joint_qvel(m, d, j)[0] * CONTROL_DT for j in joints], atol=1e-12)
            obs, *_ = env.step(rng.uniform(-1, 1, 4).astype(np.float32))
        if task == "FetchPickAndPlace":  # the block rests on the table top
            assert x["object_position"][2] - 0.025 == pytest.approx(FETCH_TABLE_HEIGHT, abs=0.002)
    finally:
        env.close()


def test_torchrl_env_is_float32_runs_50_steps_and_never_terminates():
    from torchrl_rlingua.envs import make_task_env

    env = make_task_env("FetchPush", seed=0)
    assert env.observation_spec["observation"].dtype == torch.float32
    td = env.rollout(60, break_when_any_done=False)
    for key in ("observation", "achieved_goal", "desired_goal"):
        assert td[key].dtype == torch.float32
    assert td["observation"].shape[-1] == 25
    assert not td["next", "terminated"].any()
    truncated = td["next", "truncated"].reshape(-1)
    assert truncated[49] and truncated.sum() == 1  # the 50th step ends the episode
    assert td["next", "success"].dtype == torch.bool
    assert env.goal_reward_fn is not None and env.task_spec.success_at == "final"
    env.close()


class Overshoot:
    """Goes to the target, then (from step 25 on) flies up and away: succeeds on the way, not at the end."""

    def __init__(self):
        self.t = 0

    def start_episode(self, seed):
        self.t = 0

    def __call__(self, gripper_position, target_position):
        self.t += 1
        if self.t <= 25:
            return np.array([*(target_position - gripper_position), 0.0])
        return np.array([0.05, 0.0, 0.05, 0.0])


def test_final_step_success_differs_from_ever_succeeded():
    report = evaluate_controller("FetchReach", Overshoot(), episodes=3, seed=0)
    assert report.success_at == "final"
    assert report.success_rate == 0.0 and report.ever_success_rate == 1.0
    assert "at the final step (ever succeeded 1.00)" in report.summary()

    from torchrl_rlingua.envs import make_task_env
    from torchrl_rlingua.evaluation import evaluate_policy

    class OvershootPolicy(torch.nn.Module):
        def forward(self, td):
            error = td["desired_goal"] - td["observation"][..., :3]
            step = td.get("step_count").float()
            toward = torch.cat([(error / 0.05).clamp(-1, 1), torch.zeros(1)])
            td["action"] = torch.where(step < 25, toward, torch.tensor([1.0, 0.0, 1.0, 0.0]))
            return td

    result = evaluate_policy(make_task_env("FetchReach", seed=0), OvershootPolicy(), 3, seed=1)
    assert result.success_rate == result.final_success_rate == 0.0 and result.ever_success_rate == 1.0


@functools.lru_cache(maxsize=None)
def shipped_report(task: str):
    """The polished controller over the task's first ``EPISODES[task]`` seeded episodes (run once)."""
    return evaluate_controller(task, load_task_controller(task), episodes=EPISODES[task], seed=0)


@pytest.mark.parametrize("task", FETCH_TASKS)
def test_shipped_controller_meets_its_measured_rate(task):
    n = EPISODES[task]
    report = shipped_report(task)
    assert report.controller_errors == 0, report.first_error
    assert report.success_rate >= MEASURED_RATE[task] - tolerance(MEASURED_RATE[task], n), report.summary()


@pytest.mark.parametrize("task", FETCH_TASKS)
def test_draft_is_worse_than_the_polished_controller(task):
    n = EPISODES[task]
    polished = shipped_report(task)
    draft = evaluate_controller(task, load_task_controller(task, variant="draft"), episodes=n, seed=0)
    assert draft.controller_errors == 0, draft.first_error
    assert draft.success_rate < polished.success_rate, (draft.summary(), polished.summary())
    assert draft.success_rate <= DRAFT_RATE[task] + tolerance(DRAFT_RATE[task], n), draft.summary()


def test_module_docstrings_state_the_measured_rates():
    for task, module in MODULES.items():
        doc = importlib.import_module(f"torchrl_rlingua.controllers.fetch.{module}").__doc__
        assert f"success {MEASURED_RATE[task]:.2f} over 100 seeded episodes" in doc, module
        assert f"python -m torchrl_rlingua.controllers.evaluate {task} --episodes 100" in doc, module
        draft = importlib.import_module(f"torchrl_rlingua.controllers.fetch.drafts.{module}").__doc__
        assert f"success {DRAFT_RATE[task]:.2f} over 100 seeded episodes" in draft, module
        assert f"--variant draft" in draft, module


def test_importing_gymnasium_robotics_prints_nothing():
    import subprocess
    import sys

    code = "from torchrl_rlingua.tasks import get_task; get_task('FetchReach').gym_env().reset(seed=0)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout == "" and out.stderr == "", (out.stdout, out.stderr)


def test_cli_controller_runs_a_fetch_controller(capsys):
    from torchrl_rlingua.cli import main

    assert main(["controller", "FetchPush", "--episodes", "5"]) == 0
    out = capsys.readouterr().out
    assert "FetchPush: success 1.00 at the final step" in out


def test_cli_trains_on_fetch_reach(tmp_path, capsys):
    from torchrl_rlingua.cli import main

    assert main(["train", "--task", "FetchReach", "--total-steps", "200", "--eval-interval", "100",
                 "--eval-episodes", "2", "--out", str(tmp_path), "--no-progress", "--batch-size", "32"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["finished"] and summary["routed_llm"] > 0
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["task"] == "FetchReach" and config["gamma"] == 0.975  # the [fetch] paper section
    header = (tmp_path / "eval.csv").read_text().splitlines()[0]
    assert "success_final" in header and "success_ever" in header


def test_prompts_describe_locked_and_moving_fingers():
    from torchrl_rlingua.llm.prompts import build_prompts
    from torchrl_rlingua.llm.tasks import load_task

    push = load_task("FetchPush")
    assert push.simulator == "gymnasium-robotics" and push.success_at == "final"
    assert push.action_dim == 4 and not push.has_gripper
    p = build_prompts(push)
    assert "locked closed" in p.stage1 and "should be [CHOICE: open, closed]" not in p.stage1
    assert "[3] gripper_command: not used in this task" in p.stage2
    pick = build_prompts(load_task("FetchPickAndPlace"))
    assert "should be [CHOICE: open, closed]" in pick.stage1
    assert "+1 opens the fingers, -1 closes them" in pick.stage2
    assert "gripper_fingers [2]" in pick.stage2


def test_automatic_feedback_explains_final_step_success():
    from torchrl_rlingua.llm.evaluation import evaluate_candidate
    from torchrl_rlingua.llm.feedback import auto_feedback
    from torchrl_rlingua.llm.tasks import load_task

    task = load_task("FetchReach")
    result = evaluate_candidate(task, Overshoot(), episodes=2, seed=0)
    text = auto_feedback(task, result)
    assert "only if the goal is met at its last step" in text
    assert "met at some step but was lost again" in text
    assert "too slow" not in text
