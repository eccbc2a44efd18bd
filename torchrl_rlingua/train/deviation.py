"""Where a trained policy departs from its controller (``rlingua eval RUN --against-controller``).

The run's actor plays deterministic held-out episodes; at every state it visits, the run's controller
is asked what it would do. The per-dimension gap ``|π(s) − a_ctrl(s)|`` (normalised actions, so 2 is
a full sign flip) over all steps, and over the last quarter of the failed episodes (where a policy
that stalls sits), points at the phase the policy has not learnt: e.g. a gripper dimension near 2
with the object held over its goal is a release the policy never makes.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from ..controllers.residual import BASE_ACTION_KEY
from ..evaluation import eval_round_seed
from .builders import make_controller
from .heldout import FIRST_HELDOUT_ROUND
from .run_dir import Run


@dataclass
class Deviation:
    """One weight set's episodes against the controller.

    ``gap_all``, ``gap_stalled``: ``[A]`` mean ``|π(s) − a_ctrl(s)|`` per action dimension over every
    step, and over the last quarter of the failed episodes (None: no failed episode);
    ``sign_flips``: ``[A]`` share of steps where the two have opposite signs and both exceed 0.5 in size.
    """

    weights: str
    episodes: int
    success: float
    mean_length: float
    gap_all: list[float]
    gap_stalled: Optional[list[float]]
    sign_flips: list[float]


def policy_against_controller(run: Run, episodes: int = 20, weights: Optional[list[str]] = None) -> list[Deviation]:
    """Play ``episodes`` held-out episodes per weight set (default: all of the run's) and compare with the controller."""
    env = run.make_env()
    actor, sets = run.load_actor(env)
    controller = None if run.config.residual else make_controller(run.config, env)  # a residual env runs its own
    out = []
    for name in weights or list(sets):
        if name not in sets:
            raise ValueError(f"the run has no {name!r} weights; it has {list(sets)}")
        env.set_seed(eval_round_seed(run.config.seed, FIRST_HELDOUT_ROUND))
        gaps, stalled, flips, solved, lengths = [], [], [], 0, []
        with sets[name].to_module(actor), set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            for _ in range(episodes):
                traj = env.rollout(10_000, actor, break_when_any_done=True)  # [T]
                if run.config.residual:  # the env's own controller acted; the action executed is its plus the correction
                    ctrl = traj.get(BASE_ACTION_KEY)
                    space = env.action_spec.space
                    policy = (ctrl + run.config.residual_scale * traj.get("action")).clamp(space.low, space.high)
                else:
                    controller.reset()
                    ctrl = torch.cat([controller(traj[t:t + 1].clone()).get(controller.out_key)
                                      for t in range(traj.shape[0])])
                    policy = traj.get("action")
                gap = (policy - ctrl).abs()  # [T, A]
                gaps.append(gap)
                flips.append(((policy * ctrl) < 0) & (policy.abs() > 0.5) & (ctrl.abs() > 0.5))
                success = bool(traj.get(("next", "success")).any())
                solved += success
                lengths.append(traj.shape[0])
                if not success:
                    stalled.append(gap[-max(1, traj.shape[0] // 4):])
        every = torch.cat(gaps)
        out.append(Deviation(name, episodes, solved / episodes, sum(lengths) / episodes, every.mean(0).tolist(),
                             torch.cat(stalled).mean(0).tolist() if stalled else None,
                             torch.cat(flips).float().mean(0).tolist()))
    env.close()
    return out


def action_dim_names(layout) -> list[str]:
    """``["gripper_displacement[0]", ..., "gripper_command"]``: one name per action dimension of an ActionLayout."""
    return [f.name if f.size == 1 else f"{f.name}[{i}]" for f in layout.fields for i in range(f.size)]


def format_deviations(deviations: list[Deviation], dims: list[str]) -> str:
    """A plain-text table: one block per weight set, one row per action dimension."""
    lines = []
    for d in deviations:
        lines.append(f"{d.weights}: success {d.success:.2f} over {d.episodes} held-out episodes, "
                     f"mean length {d.mean_length:.1f} steps")
        width = max(len(n) for n in dims)
        lines.append(f"  {'action dim':{width}s} {'|π−ctrl| all':>13s} {'last ¼ failed':>14s} {'sign flips':>11s}")
        for i, dim in enumerate(dims):
            stalled = "-" if d.gap_stalled is None else f"{d.gap_stalled[i]:.2f}"
            lines.append(f"  {dim:{width}s} {d.gap_all[i]:13.2f} {stalled:>14s} {d.sign_flips[i]:11.2f}")
    return "\n".join(lines)
