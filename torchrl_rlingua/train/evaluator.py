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
