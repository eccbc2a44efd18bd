"""Deterministic evaluation of a policy (the controller is never used here)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Optional

import numpy as np
import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type


@dataclass
class EvalResult:
    """Deterministic evaluation figures. ``success_rate`` follows the task's convention (``success_at``):
    the share of episodes solved at any step (``ever_success_rate``) or at their last step
    (``final_success_rate``, the Fetch convention); both are reported."""

    success_rate: float
    mean_return: float
    mean_length: float
    episodes: int
    ever_success_rate: float = 0.0
    final_success_rate: float = 0.0


def eval_round_seed(run_seed: int, round_index: int) -> int:
    """Seed of the ``round_index``-th evaluation of a training run seeded ``run_seed``.

    Each round sees fresh episodes, and the same ones after a ``--resume`` (an env's own seeded
    episode stream restarts at round 0 with the process). Offset from the training seed so that
    eval episodes never replay training ones.
    """
    return int(np.random.SeedSequence([run_seed + 10_000, round_index]).generate_state(1)[0])


@torch.no_grad()
def evaluate_policy(env, policy, episodes: int = 50, *, max_steps: int | None = None, seed: int | None = None,
                    success_at: str | None = None,
                    on_episode: Optional[Callable[[object, bool], None]] = None) -> EvalResult:
    """Run ``episodes`` deterministic episodes and measure how many solve the task.

    Args:
        env: a single (unbatched) TorchRL env with a ``("next", "success")`` entry.
        policy: TensorDict module writing ``"action"``; run under ``ExplorationType.DETERMINISTIC``,
            so exploration noise and the controller mixer are inactive.
        max_steps: per-episode cap (the env's own horizon ends episodes first).
        seed: when given, the env is re-seeded first so evaluations are comparable across calls.
        success_at: ``"ever"`` (solved at any step) or ``"final"`` (at the last step); default: the
            env's task spec's, else ``"ever"``.
        on_episode: called after each episode with its trajectory (a TensorDict ``[T]``, as
            ``env.rollout`` returns it) and whether it was solved under ``success_at``.
    """
    if success_at is None:
        spec = getattr(env, "task_spec", None)
        success_at = spec.success_at if spec is not None else "ever"
    if success_at not in ("ever", "final"):
        raise ValueError(f"success_at must be 'ever' or 'final', got {success_at!r}")
    if seed is not None:
        env.set_seed(seed)
    ever, final, returns, lengths = [], [], [], []
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        for _ in range(episodes):
            traj = env.rollout(max_steps or 10_000, policy, break_when_any_done=True)
            success = traj.get(("next", "success")).reshape(traj.shape[-1], -1).any(-1)
            ever.append(bool(success.any()))
            final.append(bool(success[-1]))
            if on_episode is not None:
                on_episode(traj, final[-1] if success_at == "final" else ever[-1])
            returns.append(float(traj.get(("next", "reward")).sum()))
            lengths.append(traj.shape[-1])
    n = max(episodes, 1)
    ever_rate, final_rate = sum(ever) / n, sum(final) / n
    return EvalResult(final_rate if success_at == "final" else ever_rate, sum(returns) / n, sum(lengths) / n,
                      episodes, ever_success_rate=ever_rate, final_success_rate=final_rate)
