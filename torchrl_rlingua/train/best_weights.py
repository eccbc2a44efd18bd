"""`BestWeights`: the actor weights at the best point of a run, kept so that the run can hand them over.

With an imperfect controller a repair can be lost again while p and the imitation stay on
(push_button `offset-2cm`: 0.84 held-out at 30 000 steps, 0.415 at 60 000;
docs/imperfect_controllers.md), and the weights of the good stretch are gone by the end. After every
evaluation this keeps a copy of the weight set (live, TD3's target, the average) with the highest
mean success over the window of evals ending there, the same window and sets that
:func:`~.evaluator.deployed_weights` compares at the end; the run hands the copy over (``deployed``
= ``"best"``) when its mean beats every final weight set's. Training evals only: held-out episodes
never choose. Not in the RLingua paper; on by default (``--no-keep-best``).

The copy is written to ``<out>/best_actor.pt`` with each checkpoint (so the file and
``progress.json``'s ``best`` always describe the same weights), as ``{"meta", "params"}``.
"""
from __future__ import annotations

import io
from pathlib import Path
from typing import Callable, Optional

import torch
from tensordict import TensorDict, TensorDictBase

from ..atomic_files import write_bytes_atomic
from .evaluator import DEPLOY_WINDOW, best_of, success_of, weight_columns, window_means

BEST_FILE = "best_actor.pt"


class BestWeights:
    """The best weights so far (module docstring).

    Args:
        window: evals averaged for a point's score; a point is scored once ``window`` evals with the
            same weight sets exist (the first ``window - 1`` never are).

    :attr:`meta` is ``{"step", "weights", "score", "success"}`` of the kept copy (``weights``: the set
    it is a copy of; ``success``: that set's success at ``step``), None until the first full window.
    """

    def __init__(self, window: int = DEPLOY_WINDOW):
        if window < 1:
            raise ValueError(f"window must be >= 1, got {window}")
        self.window = int(window)
        self.meta: Optional[dict] = None
        self.params: Optional[TensorDictBase] = None
        self._unsaved = False

    def observe(self, evals: list[dict], params_of: Callable[[str], TensorDictBase]) -> bool:
        """Score the last eval of ``evals``; keep ``params_of(weight set)`` (copied to the CPU) when it
        scores at least the kept one (a tie keeps the later weights). Returns whether it was kept."""
        if not evals:
            return False
        sets = weight_columns(evals[-1]).keys()
        if sum(1 for e in evals if weight_columns(e).keys() == sets) < self.window:
            return False
        means = window_means(evals, self.window)
        name = best_of(means)
        if self.meta is not None and means[name] < float(self.meta["score"]) - 1e-9:
            return False
        self.meta = {"step": int(float(evals[-1]["step"])), "weights": name, "score": means[name],
                     "success": success_of(evals[-1], name)}
        self.params = params_of(name).detach().to("cpu").clone()
        self._unsaved = True
        return True

    def save(self, folder: str | Path) -> None:
        """Write the kept copy to ``folder/best_actor.pt`` if it changed since the last save."""
        if not self._unsaved or self.params is None:
            return
        buffer = io.BytesIO()
        torch.save({"meta": self.meta, "params": self.params.to_dict()}, buffer)
        write_bytes_atomic(Path(folder) / BEST_FILE, buffer.getvalue())
        self._unsaved = False

    def load(self, folder: str | Path, meta: dict) -> bool:
        """Restore the copy that ``meta`` (``progress.json``'s ``best``) describes from ``folder``;
        False (nothing kept) when the file is missing or holds other weights."""
        params, saved = load_best_weights(folder)
        if params is None or saved != meta:
            self.meta, self.params = None, None
            return False
        self.meta, self.params, self._unsaved = dict(meta), params, False
        return True


def load_best_weights(folder: str | Path) -> tuple[Optional[TensorDictBase], Optional[dict]]:
    """``(params, meta)`` from ``folder/best_actor.pt``, ``(None, None)`` without one."""
    path = Path(folder) / BEST_FILE
    if not path.exists():
        return None, None
    saved = torch.load(path, map_location="cpu", weights_only=True)
    return TensorDict(saved["params"], batch_size=[]), saved["meta"]
