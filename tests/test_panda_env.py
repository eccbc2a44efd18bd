"""Seeding of the panda-gym adapter: a seed fixes every episode, not just the first."""
from __future__ import annotations

import torch

from torchrl_rlingua.envs import make_task_env


def episode_goals(seed: int, episodes: int = 4) -> torch.Tensor:
    """Desired goals of ``episodes`` successive resets, ``[episodes, 3]``."""
    env = make_task_env("PandaPush", seed=seed)
    goals = torch.stack([env.reset()["desired_goal"] for _ in range(episodes)])
    env.close()
    return goals


def test_seed_repeats_every_episode():
    first, again = episode_goals(3), episode_goals(3)
    torch.testing.assert_close(first, again)  # panda-gym alone redraws from OS entropy after episode 1
    assert not torch.allclose(first[1], first[2])  # episodes still differ from one another


def test_other_seed_gives_other_episodes():
    assert not torch.allclose(episode_goals(3), episode_goals(4))
