"""Deterministic evaluation: seeded rounds see reproducible, fresh episodes."""
import numpy as np
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule

from torchrl_rlingua.envs import make_task_env
from torchrl_rlingua.evaluation import eval_round_seed, evaluate_policy


def goal_recording_policy(env, seen: list) -> TensorDictModule:
    """Zero actions; records the desired goal of every step it acts on."""
    dim = env.action_spec.shape[-1]

    def act(goal):
        seen.append(goal.clone())
        return torch.zeros(*goal.shape[:-1], dim)

    return TensorDictModule(act, in_keys=["desired_goal"], out_keys=["action"])


def first_goals(env, round_seed: int, episodes: int = 3) -> torch.Tensor:
    seen = []
    evaluate_policy(env, goal_recording_policy(env, seen), episodes, max_steps=1, seed=round_seed)
    return torch.stack(seen)


def test_a_round_seed_replays_its_episodes_in_a_fresh_env():
    goals = first_goals(make_task_env("PandaReach"), eval_round_seed(0, 3))
    again = first_goals(make_task_env("PandaReach"), eval_round_seed(0, 3))
    torch.testing.assert_close(goals, again)


def test_rounds_and_runs_see_different_episodes():
    env = make_task_env("PandaReach")
    rounds = [first_goals(env, eval_round_seed(0, k)) for k in range(3)] + [first_goals(env, eval_round_seed(1, 0))]
    for i in range(len(rounds)):
        for j in range(i):
            assert not torch.allclose(rounds[i], rounds[j])


def test_failure_diagnostics_replay_the_trackers_over_a_policys_failed_episodes():
    """A policy that shoves the cube along +x: its failed episodes' diagnostics are the tracker's reading
    of their trajectories (off the table where the cube's last height is below the table top)."""
    from torchrl_rlingua.controllers import ControllerModule
    from torchrl_rlingua.envs import make_task_env
    from torchrl_rlingua.train.failures import FailureDiagnostics, format_failures

    def shove(gripper_position, object_position):
        g, o = gripper_position, object_position
        if g[2] > o[2] + 0.01 and g[0] > o[0] - 0.06:  # above: get behind the cube
            step = np.array([o[0] - 0.09 - g[0], o[1] - g[1], 0.0])
        elif g[2] > o[2] + 0.01:  # behind: down to its height
            step = np.array([0.0, o[1] - g[1], o[2] - g[2]])
        else:  # through it, at full speed
            step = np.array([0.05, 0.0, 0.0])
        return np.clip(step, -0.05, 0.05)

    env = make_task_env("PandaPush")
    policy = ControllerModule(shove, observation_layout=env.observation_layout, action_layout=env.action_layout)
    failures, trajectories = FailureDiagnostics(env), []

    def both(traj, solved):
        trajectories.append((traj, solved))
        failures(traj, solved)

    result = evaluate_policy(env, policy, 6, seed=0, on_episode=both)
    summary = failures.summary()
    failed = [t for t, solved in trajectories if not solved]
    assert summary["episodes"] == 6 and summary["failed"] == len(failed) == round(6 * (1 - result.success_rate))
    z = env.observation_layout.fields["object_position"].start + 2
    off = [float(t.get(("next", "observation"))[-1, z] < env.task_spec.table_height - 0.05) for t in failed]
    assert 0 < sum(off) < len(off)  # some cubes left the table, some did not
    assert summary["diagnostics"]["frac_off_table/object"] == pytest.approx(sum(off) / len(off))
    assert format_failures("policy", summary).startswith(f"policy: {len(failed)} of 6 failed; frac_")
