"""Deterministic evaluation of a policy (the controller is never used here)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type


@dataclass
class EvalResult:
    success_rate: float
    mean_return: float
    mean_length: float
    episodes: int


def eval_round_seed(run_seed: int, round_index: int) -> int:
    """Seed of the ``round_index``-th evaluation of a training run seeded ``run_seed``.

    Each round sees fresh episodes, and the same ones after a ``--resume`` (an env's own seeded
    episode stream restarts at round 0 with the process). Offset from the training seed so that
    eval episodes never replay training ones.
    """
    return int(np.random.SeedSequence([run_seed + 10_000, round_index]).generate_state(1)[0])


@torch.no_grad()
def evaluate_policy(env, policy, episodes: int = 50, *, max_steps: int | None = None, seed: int | None = None) -> EvalResult:
    """Run ``episodes`` deterministic episodes; an episode succeeds if ``("next", "success")`` is ever True.

    Args:
        env: a single (unbatched) TorchRL env with a ``success`` entry.
        policy: TensorDict module writing ``"action"``; run under ``ExplorationType.DETERMINISTIC``,
            so exploration noise and the controller mixer are inactive.
        max_steps: per-episode cap (the env's own horizon ends episodes first).
        seed: when given, the env is re-seeded first so evaluations are comparable across calls.
    """
    if seed is not None:
        env.set_seed(seed)
    successes, returns, lengths = [], [], []
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        for _ in range(episodes):
            traj = env.rollout(max_steps or 10_000, policy, break_when_any_done=True)
            successes.append(bool(traj.get(("next", "success")).any()))
            returns.append(float(traj.get(("next", "reward")).sum()))
            lengths.append(traj.shape[-1])
    n = max(episodes, 1)
    return EvalResult(sum(successes) / n, sum(returns) / n, sum(lengths) / n, episodes)
