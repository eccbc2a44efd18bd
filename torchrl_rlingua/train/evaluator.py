"""Evaluation during training: the live actor and, on the same episodes, TD3's target actor and (with weight averaging) the averaged one."""
from __future__ import annotations

import time
from contextlib import contextmanager
from typing import Optional

from tensordict import TensorDictBase

from ..averaging import WeightAverage
from ..evaluation import eval_round_seed, evaluate_policy

#: Eval round of the evaluation at step 0 (round k >= 0 is the k-th evaluation after it).
INITIAL_EVAL_ROUND = 999_999
#: Eval round of the controller-alone evaluation at the start of a run.
CONTROLLER_EVAL_ROUND = 999_998
#: Eval round of the controller-alone episodes the ``competence`` schedule is fitted on.
COMPETENCE_ROUND = 999_997
#: Evaluations compared by :func:`deployed_weights`.
DEPLOY_WINDOW = 5


#: The weight sets a run may hand over, in the order that breaks a tie.
WEIGHT_SETS = ("average", "live", "target")


def _present(entry: dict, column: str) -> bool:
    return entry.get(column) not in (None, "")


def weight_columns(entry: dict) -> dict[str, str]:
    """``{weight set: eval column}`` of the sets an eval entry has: ``success`` is the averaged actor's
    in ``eval_average`` runs (then ``success_online`` is the live one's), else the live actor's;
    ``success_target`` is TD3's target actor's (``eval_target``)."""
    columns = {"average": "success", "live": "success_online"} if _present(entry, "success_online") else {"live": "success"}
    if _present(entry, "success_target"):
        columns["target"] = "success_target"
    return columns


def success_of(entry: dict, weights: str) -> float:
    """The success of ``weights`` (a :data:`WEIGHT_SETS` name) in one eval entry."""
    columns = weight_columns(entry)
    if weights not in columns:
        raise KeyError(f"the eval entry has no {weights!r} weights; it has {list(columns)}")
    return float(entry[columns[weights]])


def window_means(evals: list[dict], window: int = DEPLOY_WINDOW) -> dict[str, float]:
    """``{weight set: mean success}`` over the last ``window`` evals that played the same weight sets
    as the last one (fewer where the run has fewer; ``{}`` without evals)."""
    if window < 1:
        raise ValueError(f"window must be >= 1, got {window}")
    if not evals:
        return {}
    names = weight_columns(evals[-1])
    rows = [e for e in evals if weight_columns(e).keys() == names.keys()][-window:]
    return {name: sum(float(e[column]) for e in rows) / len(rows) for name, column in names.items()}


def best_of(means: dict[str, float]) -> str:
    """The weight set with the highest mean (a tie goes to the earlier in :data:`WEIGHT_SETS`)."""
    top = max(means.values())
    return next(name for name in WEIGHT_SETS if name in means and means[name] > top - 1e-9)


def deployed_weights(evals: list[dict], window: int = DEPLOY_WINDOW, best: Optional[dict] = None) -> str:
    """The weight set a run hands over: ``"average"``, ``"live"`` or ``"target"``, whichever has the
    highest mean success over the last ``window`` training evaluations that played all of them (a tie
    goes to the earlier in :data:`WEIGHT_SETS`; ``"live"`` when the run evaluated only that); or
    ``"best"``, the weights a :class:`~torchrl_rlingua.train.best_weights.BestWeights` kept at an
    earlier eval, when their window's mean (``best["score"]``) beats every final set's.

    The slow average stops late collapses with good controllers, but where the live actor leaves an
    imperfect controller's solution the average lags at it (push_button with a controller 2.2 cm off:
    live 0.83, average 0.27 on 200 held-out episodes); without an average, TD3's target actor was
    the steadier one (FetchPush seed 1: live 0.81, target 0.915). All play the same episodes at every
    evaluation, so the choice is made on training-time evidence only; held-out episodes
    (``rlingua eval``) are never used for it.

    Args:
        evals: eval entries in step order (``progress.json``'s or ``eval.csv``'s rows; values may be
            strings): ``success`` and, where evaluated, ``success_online`` and ``success_target``.
        best: ``{"step", "weights", "score", "success"}`` of the kept weights (summary.json's ``best``).
    """
    means = window_means(evals, window)
    if not means:
        return "live"
    final = best_of(means)
    if best is not None and int(best["step"]) < int(float(evals[-1]["step"])) and float(best["score"]) > means[final] + 1e-9:
        return "best"
    return final


class TrainingEvaluator:
    """Round ``k`` of a run seeded ``seed`` plays ``episodes`` deterministic episodes seeded
    ``eval_round_seed(seed, k)`` (fresh ones each round, the same ones after a resume).

    Each round's entry: ``step``, ``success`` (the task's convention), ``success_final`` and
    ``success_ever``, ``return``, ``wall_time`` (seconds since the run began, across resumes) and
    ``p``. With an ``average``, ``success``/``return`` are the averaged actor's and
    ``success_online`` the live actor's, on the same episodes (a paired comparison). With
    ``target`` (TD3's target actor parameters, as the loss holds them: read at each round, so the
    latest Polyak average plays), ``success_target`` is its success on those episodes too.
    """

    def __init__(self, env, actor, *, episodes: int, seed: int, average: Optional[WeightAverage] = None,
                 target: Optional[TensorDictBase] = None, logger=None, started: float | None = None):
        self.env, self.actor, self.average, self.target, self.logger = env, actor, average, target, logger
        self.episodes, self.seed = episodes, seed
        self.started = time.time() if started is None else started
        #: Wall-clock seconds this process spent evaluating (the policy's rounds and the controller's).
        self.seconds = 0.0

    @contextmanager
    def timed(self):
        """Count the seconds spent inside as evaluation time (:attr:`seconds`)."""
        began = time.time()
        try:
            yield
        finally:
            self.seconds += time.time() - began

    def controller_success(self, controller, round_index: int, env=None) -> float:
        """The controller alone, on a round of its own (a TensorDict module writing ``"action"``), on
        ``env`` (default: the eval env; a residual run passes the plain task's)."""
        with self.timed():
            return evaluate_policy(env if env is not None else self.env, controller, self.episodes,
                                   seed=eval_round_seed(self.seed, round_index)).success_rate

    def __call__(self, step: int, round_index: int, p: float) -> dict:
        with self.timed():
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
        if self.target is not None:
            device = next(self.actor.parameters()).device
            with self.target.data.to(device).to_module(self.actor):
                entry["success_target"] = evaluate_policy(self.env, self.actor, self.episodes, seed=round_seed).success_rate
        if self.logger is not None:
            for column in ("success", "success_online", "success_target"):
                if column in entry:
                    self.logger.log_scalar(f"eval/{column}", entry[column], step=step)
        return entry
