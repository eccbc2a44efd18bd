"""The task registry: built-in tasks, and a user's goal env registered in a few lines and trained unchanged."""
import json
import sys
import textwrap

import pytest
import torch

from torchrl_rlingua.tasks import TaskSpec, UnknownTaskError, get_task, register_task, task_names, unregister_task


def test_builtin_tasks_are_registered_once_with_their_families():
    panda, rlbench = task_names("panda"), task_names("rlbench")
    assert panda == ["PandaReach", "PandaPush", "PandaPickAndPlace", "PandaSlide", "PandaStack"]
    assert len(rlbench) == 12 and rlbench[0] == "push_button" and rlbench[-1] == "phone_on_base"
    assert get_task("push").name == get_task("PandaPush-v3").name == "PandaPush"
    with pytest.raises(UnknownTaskError, match="unknown task 'Pusher'"):
        get_task("Pusher")


def test_a_misspelt_task_or_variant_names_the_close_one_and_nothing_far_is_suggested():
    from torchrl_rlingua.controllers import UnknownVariantError, load_task_controller

    with pytest.raises(UnknownTaskError, match=r"'push_buton' \(did you mean 'push_button'\?\); registered: "):
        get_task("push_buton")
    with pytest.raises(UnknownTaskError, match=r"'pandapickandplac' \(did you mean 'PandaPickAndPlace'\?\)"):
        get_task("pandapickandplac")
    with pytest.raises(UnknownTaskError) as err:
        get_task("Humanoid")
    assert "did you mean" not in str(err.value)
    with pytest.raises(UnknownVariantError, match=r"'short-stand-off' \(did you mean 'short-standoff'\?\)"):
        load_task_controller("PandaPush", variant="short-stand-off")
    with pytest.raises(UnknownVariantError) as err:
        load_task_controller("PandaPush", variant="sloppy")
    assert "did you mean" not in str(err.value)


def test_importing_the_registry_does_not_import_robosuite():
    import subprocess

    code = "import sys; from torchrl_rlingua.tasks import task_names; task_names(); print('robosuite' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip() == "False", out.stderr[-2000:]


def test_a_task_name_may_not_be_taken_twice():
    spec = get_task("PandaReach")
    with pytest.raises(ValueError, match="already registered"):
        register_task(TaskSpec(name="reach", family="mine", make_gym_env=spec.make_gym_env,
                               observation_layout=spec.observation_layout, action_layout=spec.action_layout))


FETCH_STYLE_MODULE = '''
"""A user's goal env, registered in a few lines: Fetch-style (float64 observations, no termination
on success, judged at the final step)."""
import gymnasium as gym
import numpy as np

from torchrl_rlingua.layouts import ActionLayout, ObservationLayout
from torchrl_rlingua.tasks import GoalSpec, TaskSpec, register_task


class PointReach(gym.Env):
    """A point that moves by 0.05 * action per step towards a goal; 20 steps, never terminates."""

    def __init__(self, render_mode=None):
        box = lambda n: gym.spaces.Box(-np.inf, np.inf, (n,), np.float64)
        self.observation_space = gym.spaces.Dict(observation=box(3), achieved_goal=box(3), desired_goal=box(3))
        self.action_space = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
        self.t = 0

    def _obs(self):
        return {"observation": self.pos.copy(), "achieved_goal": self.pos.copy(), "desired_goal": self.goal.copy()}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = self.np_random.uniform(-0.2, 0.2, 3)
        self.goal = self.np_random.uniform(-0.2, 0.2, 3)
        self.t = 0
        return self._obs(), {"is_success": 0.0}

    def step(self, action):
        self.pos = self.pos + 0.05 * np.clip(action, -1, 1)
        self.t += 1
        success = float(np.linalg.norm(self.pos - self.goal) < 0.05)
        return self._obs(), success - 1.0, False, self.t >= 20, {"is_success": success}


def controller(gripper_position, target_position):
    return target_position - gripper_position


register_task(TaskSpec(
    name="PointReachTest", family="point",
    make_gym_env=lambda seed=None, **kwargs: PointReach(**kwargs),
    observation_layout=ObservationLayout({"gripper_position": ("observation", 0, 3),
                                          "target_position": ("desired_goal", 0, 3)}),
    action_layout=ActionLayout([("gripper_displacement", 3, 0.05)]),
    goal=GoalSpec(threshold=0.05), terminates_on_success=False, success_at="final",
    controllers={"polished": controller},
), replace=True)
'''


@pytest.fixture
def user_task_module(tmp_path, monkeypatch):
    (tmp_path / "my_point_tasks.py").write_text(textwrap.dedent(FETCH_STYLE_MODULE))
    monkeypatch.syspath_prepend(str(tmp_path))
    yield "my_point_tasks:PointReachTest"
    unregister_task("PointReachTest", missing_ok=True)
    sys.modules.pop("my_point_tasks", None)


def test_a_user_goal_env_is_a_task_everywhere(user_task_module):
    from torchrl_rlingua.controllers import load_task_controller
    from torchrl_rlingua.controllers.evaluate import evaluate_controller
    from torchrl_rlingua.envs import make_task_env

    spec = get_task(user_task_module)  # imports the module, which registers the task
    env = make_task_env(spec.name, seed=0)
    td = env.rollout(25, break_when_any_done=False)
    assert td["observation"].dtype == torch.float32  # float64 cast
    assert td["next", "terminated"].sum() == 0 and td["next", "truncated"][19]  # runs its 20 steps
    report = evaluate_controller(spec.name, load_task_controller(spec.name), episodes=5)
    assert report.success_rate == 1.0  # the controller alone, through the one evaluator


def test_success_at_the_final_step_differs_from_ever_succeeded(user_task_module):
    from torchrl_rlingua.envs import make_task_env
    from torchrl_rlingua.evaluation import evaluate_policy

    spec = get_task(user_task_module)
    env = make_task_env(spec.name, seed=0)

    class Overshoot(torch.nn.Module):
        """Heads for the goal, then keeps going past it: succeeds on the way, not at the end."""

        def forward(self, td):
            direction = td["desired_goal"] - td["observation"]
            step = td.get("step_count", torch.zeros(1)).float()
            td["action"] = torch.where(step < 12, (direction / 0.05).clamp(-1, 1), -torch.ones(3))
            return td

    result = evaluate_policy(env, Overshoot(), 10, seed=1)
    assert result.success_rate == result.final_success_rate < result.ever_success_rate


def test_a_user_goal_env_trains_through_rlingua_train(user_task_module, tmp_path, capsys):
    from torchrl_rlingua.cli import main

    assert main(["train", "--task", user_task_module, "--total-steps", "300", "--eval-interval", "150",
                 "--eval-episodes", "5", "--out", str(tmp_path), "--no-progress", "--batch-size", "32"]) == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["finished"] and summary["routed_llm"] > 0
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["task"] == user_task_module and config["gamma"] == 0.98  # the [default] paper section
    header = (tmp_path / "eval.csv").read_text().splitlines()[0]
    assert "success_final" in header and "success_ever" in header


def test_hindsight_relabelling_leaves_termination_alone_on_envs_that_do_not_end_on_success(user_task_module):
    from torchrl_rlingua.train import resolve
    from torchrl_rlingua.train import builders as B

    cfg = resolve({"task": user_task_module, "total_steps": 200}).config
    env = B.make_env(cfg, seed=0)
    buffers = B.make_replay_buffers(cfg, env)
    assert buffers.rl_buffer._transform[0].success_fn is None
    panda = resolve({"task": "PandaReach", "total_steps": 200}).config
    assert B.make_replay_buffers(panda, B.make_env(panda)).rl_buffer._transform[0].success_fn is not None
