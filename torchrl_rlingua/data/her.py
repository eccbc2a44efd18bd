"""Hindsight relabelling for episodes split across two replay buffers.

RLingua routes each env step to one of two buffers (controller steps and policy steps), so
neither buffer holds whole episodes. TorchRL's :class:`~torchrl.data.HERReplayBuffer` finds
episodes from contiguous ``done`` flags in its own storage; fed a split episode it either mixes
goals from other trajectories or, with a segment marker, can only look a few steps ahead (with
p = 0.25 the policy's runs last ~4 steps on average). Here instead every routed transition keeps
a pointer into a shared :class:`GoalStore` that holds the *whole* episode's achieved goals:

    ("her", "index")  int64  position of this step's achieved goal in the store
    ("her", "end")    int64  position of the episode's last step

and :class:`GoalRelabel`, a replay-buffer transform, draws the "future" goal from
``[index, end]``: always the same episode, never an earlier step.
"""
from __future__ import annotations

from typing import Callable

import torch
from tensordict import TensorDictBase
from torch import nn
from torchrl.envs.transforms import Transform

HER_INDEX = ("her", "index")
HER_END = ("her", "end")


class GoalStore(nn.Module):
    """A ring buffer of achieved goals, written one complete episode at a time.

    Args:
        capacity: number of steps kept. Size it at least as large as the number of env steps
            whose transitions can still be sampled (both buffers' capacities, or the training
            budget); rows pointing at overwritten goals are simply not relabelled.
        goal_dim: goal size ``G``.

    Positions are monotonic step counts; the slot is ``position % capacity``.
    """

    def __init__(self, capacity: int, goal_dim: int):
        super().__init__()
        self.capacity = int(capacity)
        self.register_buffer("goals", torch.zeros(self.capacity, goal_dim))
        self.register_buffer("traj_ids", torch.full((self.capacity,), -1, dtype=torch.int64))
        self.register_buffer("count", torch.zeros((), dtype=torch.int64))

    def write_episode(self, achieved_goals: torch.Tensor, traj_id: int = -1) -> tuple[torch.Tensor, torch.Tensor]:
        """Store one episode's ``[T, G]`` achieved goals; return its ``(index [T], end [T])``."""
        t = achieved_goals.shape[0]
        return self.write_episodes(achieved_goals, torch.tensor([t]), torch.tensor([traj_id]))

    def write_episodes(self, achieved_goals: torch.Tensor, lengths: torch.Tensor,
                       traj_ids: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Store ``E`` consecutive episodes at once: ``achieved_goals [N, G]`` (N = ``lengths.sum()``),
        ``lengths int64[E]``, ``traj_ids int64[E]``; return ``(index [N], end [N])``."""
        n = achieved_goals.shape[0]
        if int(lengths.sum()) != n:
            raise ValueError(f"episode lengths sum to {int(lengths.sum())}, but {n} achieved goals were given")
        start = int(self.count)
        index = torch.arange(start, start + n)
        slots = (index % self.capacity).to(self.goals.device)
        self.goals[slots] = achieved_goals.to(self.goals.device, self.goals.dtype)
        self.traj_ids[slots] = torch.repeat_interleave(traj_ids, lengths).to(self.goals.device)
        self.count.add_(n)
        return index, torch.repeat_interleave(start + lengths.cumsum(0) - 1, lengths)

    def valid(self, index: torch.Tensor) -> torch.Tensor:
        """True where ``index`` still points at a stored (not overwritten) step."""
        return (index >= int(self.count) - self.capacity) & (index < int(self.count))

    def get(self, index: torch.Tensor) -> torch.Tensor:
        return self.goals[(index % self.capacity).to(self.goals.device)]


class GoalRelabel(Transform):
    """Replay-buffer transform: "future" hindsight relabelling from a :class:`GoalStore`.

    On each sampled batch, a fraction ``her_ratio`` of rows gets its goal replaced by the
    achieved goal (after the action) of the same or a later step of the same episode. Reward,
    ``terminated`` and ``done`` are then **recomputed** for every row from
    ``(("next", achieved_goal), desired_goal)``, so no transition bootstraps from a flag that
    belonged to its original goal.

    Args:
        goal_store: the shared store the collector writes episodes into.
        reward_fn: ``(achieved [N, G], desired [N, G]) -> reward [N, 1]``.
        success_fn: ``(achieved, desired) -> bool [N, 1]``; when given, ``terminated`` is set
            to it (panda-gym ends episodes on success). When ``None`` termination is left alone.
        her_ratio: fraction of relabelled rows (0.8 = stable-baselines3's ``n_sampled_goal=4``).

    Writes ``("her", "relabelled") bool[N, 1]`` and ``("her", "source") int64[N]`` (the store
    position the goal came from, -1 where not relabelled).
    """

    def __init__(self, goal_store: GoalStore, reward_fn: Callable, success_fn: Callable | None = None, *,
                 her_ratio: float = 0.8, achieved_goal_key: str = "achieved_goal",
                 desired_goal_key: str = "desired_goal"):
        super().__init__()
        if not 0.0 <= her_ratio <= 1.0:
            raise ValueError(f"her_ratio must be in [0, 1], got {her_ratio}")
        # Not a submodule: the collector's router owns the store and checkpoints it once.
        object.__setattr__(self, "goal_store", goal_store)
        self.reward_fn, self.success_fn = reward_fn, success_fn
        self.her_ratio = her_ratio
        self.achieved_goal_key, self.desired_goal_key = achieved_goal_key, desired_goal_key

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        index, end = tensordict.get(HER_INDEX), tensordict.get(HER_END)
        n = index.shape[0]
        future = index + (torch.rand(n, device=index.device) * (end - index + 1).float()).long().clamp_max(end - index)
        relabel = ((torch.rand(n, device=index.device) < self.her_ratio) & self.goal_store.valid(future)
                   & self.goal_store.valid(index))
        goal = tensordict.get(self.desired_goal_key)
        new_goal = torch.where(relabel.unsqueeze(-1), self.goal_store.get(future).to(goal.device, goal.dtype), goal)
        tensordict.set(self.desired_goal_key, new_goal)
        nxt = tensordict.get("next")
        if self.desired_goal_key in nxt.keys():
            nxt.set(self.desired_goal_key, new_goal)
        achieved = nxt.get(self.achieved_goal_key)
        nxt.set("reward", self.reward_fn(achieved, new_goal).to(nxt.get("reward").dtype))
        if self.success_fn is not None:
            terminated = self.success_fn(achieved, new_goal).reshape(nxt.get("terminated").shape)
            nxt.set("terminated", terminated)
            nxt.set("done", terminated | nxt.get("truncated"))
        tensordict.set(("her", "relabelled"), relabel.unsqueeze(-1))
        tensordict.set(("her", "source"), torch.where(relabel, future, torch.full_like(future, -1)))
        return tensordict

    def _call(self, tensordict: TensorDictBase) -> TensorDictBase:
        return self.forward(tensordict)
