"""Evaluation during training: the live actor and, with weight averaging, the averaged one on the same episodes."""
from __future__ import annotations

import time
from contextlib import contextmanager
from typing import Optional

from ..averaging import WeightAverage
from ..evaluation import eval_round_seed, evaluate_policy

#: Eval round of the evaluation at step 0 (round k >= 0 is the k-th evaluation after it).
INITIAL_EVAL_ROUND = 999_999
#: Eval round of the controller-alone evaluation at the start of a run.
CONTROLLER_EVAL_ROUND = 999_998
#: Evaluations compared by :func:`deployed_weights`.
DEPLOY_WINDOW = 5


def deployed_weights(evals: list[dict], window: int = DEPLOY_WINDOW) -> str:
    """The weight set a run hands over: ``"average"`` or ``"live"``, whichever has the higher mean
    success over the last ``window`` training evaluations (the average on a tie; ``"live"`` for a run
    without ``eval_average``).

    The slow average stops late collapses with good controllers, but where the live actor leaves an
    imperfect controller's solution the average lags at it (push_button with a controller 2.2 cm off:
    live 0.83, average 0.27 on 200 held-out episodes). Both play the same episodes at every
    evaluation, so the choice is made on training-time evidence only; held-out episodes
    (``rlingua eval``) are never used for it.

    Args:
        evals: eval entries in step order (``progress.json``'s or ``eval.csv``'s rows; values may be
            strings): ``success`` and, for averaged runs, ``success_online``.
    """
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    pairs = [(float(e["success"]), float(e["success_online"])) for e in evals
             if e.get("success_online") not in (None, "")]
    if not pairs:
        return "live"
    recent = pairs[-window:]
    average, live = (sum(values) / len(recent) for values in zip(*recent))
    return "live" if live > average + 1e-9 else "average"


class TrainingEvaluator:
    """Round ``k`` of a run seeded ``seed`` plays ``episodes`` deterministic episodes seeded
    ``eval_round_seed(seed, k)`` (fresh ones each round, the same ones after a resume).

    Each round's entry: ``step``, ``success`` (the task's convention), ``success_final`` and
    ``success_ever``, ``return``, ``wall_time`` (seconds since the run began, across resumes) and
    ``p``. With an ``average``, ``success``/``return`` are the averaged actor's and
    ``success_online`` the live actor's, on the same episodes (a paired comparison).
    """

    def __init__(self, env, actor, *, episodes: int, seed: int, average: Optional[WeightAverage] = None,
                 logger=None, started: float | None = None):
        self.env, self.actor, self.average, self.logger = env, actor, average, logger
        self.episodes, self.seed = episodes, seed
        self.started = time.time() if started is None else started
        #: Wall-clock seconds this process spent evaluating (the policy's rounds and the controller's).
        self.seconds = 0.0

    @contextmanager
    def _timed(self):
        began = time.time()
        try:
            yield
        finally:
            self.seconds += time.time() - began

    def controller_success(self, controller, round_index: int) -> float:
        """The controller alone, on a round of its own (a TensorDict module writing ``"action"``)."""
        with self._timed():
            return evaluate_policy(self.env, controller, self.episodes,
                                   seed=eval_round_seed(self.seed, round_index)).success_rate

    def __call__(self, step: int, round_index: int, p: float) -> dict:
        with self._timed():
            return self._evaluate(step, round_index, p)

    def _evaluate(self, step: int, round_index: int, p: float) -> dict:
        round_seed = eval_round_seed(self.seed, round_index)
        live = evaluate_policy(self.env, self.actor, self.episodes, seed=round_seed)
        result = live
        if self.average is not None:
            with self.average.applied_to(self.actor):
                result = evaluate_policy(self.env, self.actor, self.episodes, seed=round_seed)
        entry = {"step": step, "success": result.success_rate, "return": result.mean_return,
                 "wall_time": time.time() - self.started, "p": p,
                 "success_final": result.final_success_rate, "success_ever": result.ever_success_rate}
        if self.average is not None:
            entry["success_online"] = live.success_rate
        if self.logger is not None:
            self.logger.log_scalar("eval/success", result.success_rate, step=step)
            if self.average is not None:
                self.logger.log_scalar("eval/success_online", live.success_rate, step=step)
        return entry
