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
        flat = self._drop_unwritten(flat)
        # A trajectory's steps are one contiguous run of the flattened batch (one env row, in time
        # order), so runs of equal ids are its pieces: slices, not a boolean mask per trajectory.
        ids, counts = torch.unique_consecutive(traj_ids, return_counts=True)
        ends = counts.cumsum(0)
        finished = done[ends - 1]
        closed = []
        whole = []  # runs that are whole episodes, begun in this batch
        for tid, start, end, ended in zip(ids.tolist(), (ends - counts).tolist(), ends.tolist(), finished.tolist()):
            whole.append(ended and tid not in self._pending)
            if whole[-1]:
                continue
            if ended:
                closed.append(self._close_episode(tid, flat[start:end]))
            else:  # held past this batch: own its memory (a collector may reuse its batch's)
                self._pending.setdefault(tid, []).append(flat[start:end].clone())
        if any(whole):
            # Short episodes are the common case: tag them all with one gather, not one slice each.
            whole = torch.tensor(whole)
            closed.append(self._tag_episodes([flat[whole.repeat_interleave(counts)]], ids[whole], counts[whole]))
        self._write_episodes(closed)

    def flush(self) -> None:
        """Write every incomplete episode as if it had been truncated now."""
        self._write_episodes([self._close_episode(tid) for tid in list(self._pending)])

    def _drop_unwritten(self, flat: TensorDictBase) -> TensorDictBase:
        """Leave out the excluded entries before any copy, except those the episode tags still read."""
        needed = {self.flag_key, self.achieved_goal_key, self.outcome_key}
        drop = [key for key in self.exclude_keys if key not in needed]
        return flat.exclude(*drop) if drop else flat

    def _close_episode(self, tid: int, last: TensorDictBase | None = None) -> tuple[list[TensorDictBase], dict]:
        """An episode begun in an earlier batch: its held pieces (and ``last``), tagged."""
        pieces = self._pending.pop(tid, []) + ([last] if last is not None else [])
        length = sum(piece.shape[0] for piece in pieces)
        return self._tag_episodes(pieces, torch.tensor([tid]), torch.tensor([length]))

    def _tag_episodes(self, pieces: list[TensorDictBase], tids: torch.Tensor,
                      lengths: torch.Tensor) -> tuple[list[TensorDictBase], dict]:
        """Per-step tags of ``E`` consecutive episodes whose steps are ``pieces`` in order: goal-store
        positions (HER) and each episode's outcome. ``tids``, ``lengths``: ``int64[E]``."""
        tags = {}
        if self.goal_store is not None:
            goals = torch.cat([piece.get(self.achieved_goal_key) for piece in pieces], 0)
            tags[HER_INDEX], tags[HER_END] = self.goal_store.write_episodes(goals, lengths, tids)
        if self.outcome_key is not None:
            success = torch.cat([piece.get(self.outcome_key).reshape(piece.shape[0], -1).any(-1) for piece in pieces])
            episode = torch.repeat_interleave(torch.arange(lengths.shape[0]), lengths)
            if self.outcome_at == "final":
                solved = success[lengths.cumsum(0) - 1]
            else:
                solved = torch.zeros(lengths.shape[0], dtype=torch.int64).index_add_(0, episode, success.long()) > 0
            tags[self.episode_success_key] = solved[episode].unsqueeze(-1)
        return pieces, tags

    def _write_episodes(self, closed: list[tuple[list[TensorDictBase], dict]]) -> None:
        """Write closed episodes, each contiguous, with one concatenation for all of them."""
        if not closed:
            return
        pieces = [piece for episode_pieces, _ in closed for piece in episode_pieces]
        steps = pieces[0] if len(pieces) == 1 else torch.cat(pieces, 0)
        for key in closed[0][1]:
            steps.set(key, torch.cat([tags[key] for _, tags in closed], 0))
        self._write(steps)

    def _write(self, flat: TensorDictBase) -> None:
        if self.exclude_keys:
            flat = flat.exclude(*self.exclude_keys)
        flag = flat.get(self.flag_key).reshape(-1).bool()
        n, n_llm = flat.shape[0], int(flag.sum())
        if n_llm == n:
            self.llm_buffer.extend(flat)
        elif n_llm == 0:
            self.rl_buffer.extend(flat)
        else:
            # One gather, controller steps first (stable: each buffer keeps the steps' order), and two views.
            ordered = flat[torch.argsort((~flag).to(torch.uint8), stable=True)]
            self.llm_buffer.extend(ordered[:n_llm])
            self.rl_buffer.extend(ordered[n_llm:])
        self.routed_llm += n_llm
        self.routed_rl += n - n_llm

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
