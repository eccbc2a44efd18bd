"""`TransitionRouter`: writes each collected transition to exactly one of two replay buffers."""
from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torch import nn
from torchrl.data import ReplayBuffer

from ..data.her import HER_END, HER_INDEX, GoalStore

TRAJ_IDS = ("collector", "traj_ids")
MASK = ("collector", "mask")


class TransitionRouter(nn.Module):
    """Splits collected batches by a provenance flag: controller steps to ``llm_buffer``, the rest to ``rl_buffer``.

    Without a goal store, every transition is written as soon as it is collected. With one
    (hindsight relabelling), steps are held per trajectory until the episode ends; the whole
    episode's achieved goals then go to the store and each step, tagged with
    ``("her", "index")`` / ``("her", "end")``, to its buffer. Episodes still running are
    counted in :attr:`pending_frames` and kept in :meth:`state_dict`; :meth:`flush` writes them as
    truncated episodes (the collector does so when it is restored, since the env restarts).
    ``exclude_keys`` are left out of the buffers (bookkeeping the losses never read: smaller
    buffers, faster sampling).

    With ``outcome_key`` (e.g. ``("next", "success")``) steps are also held until their episode ends,
    and every step is written with ``episode_success_key bool[1]``: whether its episode was solved
    (at any step, or at its last with ``outcome_at="final"``). Imitation can then keep to the
    controller's steps of episodes that worked (see ``TD3BCLoss(imitate_successes=True)``).
    """

    def __init__(self, llm_buffer: ReplayBuffer, rl_buffer: ReplayBuffer, *, flag_key: str = "from_controller",
                 goal_store: GoalStore | None = None, achieved_goal_key=("next", "achieved_goal"),
                 exclude_keys: list | None = None, outcome_key=None, outcome_at: str = "ever",
                 episode_success_key: str = "episode_success"):
        super().__init__()
        self.exclude_keys = list(exclude_keys or [])
        self.llm_buffer, self.rl_buffer = llm_buffer, rl_buffer
        self.flag_key = flag_key
        self.goal_store = goal_store
        self.achieved_goal_key = achieved_goal_key
        if outcome_at not in ("ever", "final"):
            raise ValueError(f"outcome_at must be 'ever' or 'final', got {outcome_at!r}")
        self.outcome_key, self.outcome_at, self.episode_success_key = outcome_key, outcome_at, episode_success_key
        self.routed_llm = 0
        self.routed_rl = 0
        self._pending: dict[int, list[TensorDictBase]] = {}

    @property
    def pending_frames(self) -> int:
        return sum(part.shape[0] for parts in self._pending.values() for part in parts)

    def route(self, batch: TensorDictBase) -> None:
        """Route a collected batch of any shape ``[..., T]`` (time last, as collectors yield).

        The leading dims are workers / envs, the same ones from batch to batch; trajectory ids are
        made unique per row, because some backends (TorchRL's Ray collectors) number each worker's
        trajectories from 0.
        """
        if batch.ndim >= 2 and TRAJ_IDS in batch.keys(include_nested=True):
            rows = batch.shape[:-1].numel()
            row = torch.arange(rows).reshape(*batch.shape[:-1], 1).expand(batch.shape)
            batch = batch.clone(False)
            batch.set(TRAJ_IDS, batch.get(TRAJ_IDS) * rows + row)
        flat = batch.reshape(-1)
        if MASK in flat.keys(include_nested=True):
            flat = flat[flat.get(MASK).reshape(-1)]
        if self.flag_key not in flat.keys():
            raise KeyError(f"collected batch has no {self.flag_key!r} entry: is the ControllerMixer in the policy?")
        if self.goal_store is None and self.outcome_key is None:
            self._write(flat)
            return
        traj_ids = flat.get(TRAJ_IDS).reshape(-1)
        done = flat.get(("next", "done")).reshape(flat.shape[0], -1).any(-1)
        finished = []
        # A trajectory's steps are one contiguous run of the flattened batch (one env row, in time
        # order), so runs of equal ids are its pieces: slices, not a boolean mask per trajectory.
        ids, counts = torch.unique_consecutive(traj_ids, return_counts=True)
        ends = counts.cumsum(0)
        for tid, start, end in zip(ids.tolist(), (ends - counts).tolist(), ends.tolist()):
            self._pending.setdefault(tid, []).append(flat[start:end])
            if bool(done[end - 1]):
                finished.append(self._close_episode(tid))
            else:  # held past this batch: own its memory (a collector may reuse its batch's)
                self._pending[tid][-1] = self._pending[tid][-1].clone()
        if finished:
            self._write(torch.cat(finished, 0))

    def flush(self) -> None:
        """Write every incomplete episode as if it had been truncated now."""
        finished = [self._close_episode(tid) for tid in list(self._pending)]
        if finished:
            self._write(torch.cat(finished, 0))

    def _close_episode(self, tid: int) -> TensorDictBase:
        """Tag a finished episode's steps: goal-store positions (HER), and its outcome."""
        episode = torch.cat(self._pending.pop(tid), 0)
        if self.goal_store is not None:
            index, end = self.goal_store.write_episode(episode.get(self.achieved_goal_key), tid)
            episode.set(HER_INDEX, index)
            episode.set(HER_END, end)
        if self.outcome_key is not None:
            success = episode.get(self.outcome_key).reshape(episode.shape[0], -1).any(-1)
            solved = bool(success[-1]) if self.outcome_at == "final" else bool(success.any())
            episode.set(self.episode_success_key, torch.full((episode.shape[0], 1), solved))
        return episode

    def _write(self, flat: TensorDictBase) -> None:
        if self.exclude_keys:
            flat = flat.exclude(*self.exclude_keys)
        flag = flat.get(self.flag_key).reshape(-1).bool()
        n_llm = int(flag.sum())
        # An empty selection would still report numel() == 1, so test the counts instead.
        if n_llm:
            self.llm_buffer.extend(flat[flag])
        if n_llm < flat.shape[0]:
            self.rl_buffer.extend(flat[~flag])
        self.routed_llm += n_llm
        self.routed_rl += flat.shape[0] - n_llm

    def get_extra_state(self) -> dict:
        # Plain dicts, so that any checkpoint format can hold them.
        pending = {}
        for tid, parts in self._pending.items():
            episode = torch.cat(parts, 0)
            pending[str(tid)] = {"length": episode.shape[0], "data": episode.to_dict()}
        return {"routed_llm": self.routed_llm, "routed_rl": self.routed_rl, "pending": pending}

    def set_extra_state(self, state: dict) -> None:
        self.routed_llm, self.routed_rl = int(state["routed_llm"]), int(state["routed_rl"])
        self._pending = {
            int(tid): [TensorDict(entry["data"], batch_size=[int(entry["length"])])]
            for tid, entry in state.get("pending", {}).items()
        }
