"""Deterministic evaluation: seeded rounds see reproducible, fresh episodes."""
import torch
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
