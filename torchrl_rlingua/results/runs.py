"""Reading an experiment's run folders, and the per-run metrics.

A trained run is read through :func:`torchrl_rlingua.train.load_run` (its config, evals from
``eval.csv`` or, for a stopped run, the last checkpoint's ``progress.json``, and ``summary.json``);
a controller-alone run is its one-row ``eval.csv``. ``heldout.json`` (``rlingua eval``, or a
figure measured earlier with its provenance) gives the held-out success.
"""
from __future__ import annotations

import csv
import json
import statistics
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from ..train import load_run
from ..train.run_dir import best_meta
from ..train.evaluator import deployed_weights, success_of, weight_columns
from .experiments import RUN_NAME, Experiment

HELD_EVALS = 5  # evals averaged for last5_mean
THRESHOLDS = (0.8, 0.9)  # the steps-to columns of summary.csv
LIVE = "success_online"  # eval.csv column of the live actor in --eval-average runs


def repo_root(start: str | Path | None = None) -> Path:
    """The repository whose ``benchmarks/`` to use: ``start`` (default: the current directory) when it
    has ``benchmarks/experiments``, else the checkout this package is imported from."""
    here = Path(start) if start is not None else Path.cwd()
    if (here / "benchmarks" / "experiments").is_dir() or start is not None:
        return here
    return Path(__file__).resolve().parents[2]


def experiments_dir(root: Path) -> Path:
    return Path(root) / "benchmarks" / "experiments"


def results_dir(root: Path) -> Path:
    return Path(root) / "benchmarks" / "results"


@dataclass
class RunRecord:
    """One run folder of an experiment, read back."""

    experiment: str
    task: str
    method: str
    seed: int
    path: Path
    evals: list
    finished: bool
    summary: Optional[dict] = None
    config: object = None  # TrainConfig of a trained run
    meta: dict = field(default_factory=dict)
    heldout: Optional[dict] = None
    #: The run's controller alone, measured by the trainer at the start of the run on eval episodes of
    #: its own (summary.json or progress.json; None for td3 runs and runs from before it was recorded).
    own_controller_success: Optional[float] = None

    @property
    def averaged(self) -> bool:
        """An --eval-average run: ``success`` is the averaged actor's, ``success_online`` the live one's."""
        return bool(self.evals) and LIVE in self.evals[0] and self.evals[0][LIVE] not in ("", None)

    @property
    def best(self) -> Optional[dict]:
        """The weights the run kept as its best (``keep_best``): ``{"step", "weights", "score", "success"}``, else None."""
        return None if self.method == "controller" else best_meta(self.path, self.summary)

    @property
    def deployed(self) -> str:
        """The weight set the run hands over: ``"average"``, ``"live"``, ``"target"`` or ``"best"`` (:func:`~torchrl_rlingua.train.evaluator.deployed_weights`)."""
        return deployed_weights(self.evals, best=self.best)

    def curve(self, column: Optional[str] = None) -> tuple[list[int], list[float]]:
        """``(steps, success)`` of ``column`` (default: the deployed weights' curve, over the evals that played
        them; for ``"best"``, the curve of the weight set it was copied from)."""
        if column is None:
            deployed = self.deployed
            if deployed == "best":
                deployed = self.best["weights"]
            evals = [e for e in self.evals if deployed in weight_columns(e)]
            return [int(float(e["step"])) for e in evals], [success_of(e, deployed) for e in evals]
        return [int(float(e["step"])) for e in self.evals], [float(e[column]) for e in self.evals]


def _read_csv(path: Path) -> list[dict]:
    with open(path) as f:
        return list(csv.DictReader(f))


def read_run(path: Path, experiment: str, task: str) -> Optional[RunRecord]:
    """The run in ``path`` (``<method>-s<seed>``), or None when it has no evals yet."""
    match = RUN_NAME.match(path.name)
    if match is None:
        return None
    method, seed = match.group(1), int(match.group(2))
    heldout = json.loads((path / "heldout.json").read_text()) if (path / "heldout.json").exists() else None
    summary = json.loads((path / "summary.json").read_text()) if (path / "summary.json").exists() else None
    if method == "controller":
        if not (path / "eval.csv").exists():
            return None
        return RunRecord(experiment, task, method, seed, path, _read_csv(path / "eval.csv"), summary is not None,
                         summary)
    if not (path / "config.json").exists():
        return None
    run = load_run(path)
    if not run.evals:
        return None
    own = (run.summary or {}).get("controller_success")
    if own is None and (path / "progress.json").exists():
        own = json.loads((path / "progress.json").read_text()).get("controller_success")
    return RunRecord(experiment, task, method, seed, path, run.evals, run.finished, run.summary, run.config,
                     run.meta, heldout, None if own is None else float(own))


def experiment_runs(exp: Experiment, results: str | Path, tasks=None) -> list[RunRecord]:
    """The runs of ``exp`` found under ``results`` (declared or not), task by task, methods in the
    experiment's order, seeds ascending."""
    out = []
    order = {m: i for i, m in enumerate(exp.methods)}
    for task in exp.tasks:
        if tasks and task not in tasks:
            continue
        folder = Path(results) / task / exp.name
        if not folder.is_dir():
            continue
        records = [r for r in (read_run(p, exp.name, task) for p in folder.iterdir() if p.is_dir()) if r]
        out += sorted(records, key=lambda r: (order.get(r.method, len(order)), r.seed))
    return out


def undeclared_runs(exp: Experiment, results: str | Path) -> list[Path]:
    """Run folders under the experiment's results that its file does not declare."""
    declared = {exp.run_dir(results, *run) for run in exp.runs()}
    found = [p for task in exp.tasks for p in sorted((Path(results) / task / exp.name).glob("*-s*")) if p.is_dir()]
    return [p for p in found if p not in declared]


# -- metrics ------------------------------------------------------------------------------------------


def steps_to(steps: list[int], values: list[float], level: float) -> Optional[int]:
    """The first eval step whose success is at least ``level`` (None: never)."""
    return next((s for s, v in zip(steps, values) if v >= level), None)


def stays_above(steps: list[int], values: list[float], level: float) -> Optional[int]:
    """The first eval step from which every later eval (itself included) is at least ``level`` (None:
    the last eval is below it)."""
    held = None
    for s, v in zip(steps, values):
        if v >= level:
            held = s if held is None else held
        else:
            held = None
    return held


def min_margin(steps: list[int], values: list[float], reference: float, start: float) -> Optional[float]:
    """The lowest ``value - reference`` over the evals at ``start`` steps or later (None: no eval there);
    issue 23's "never more than 0.05 below the controller after the first 20 % of the budget" is
    ``min_margin(..., controller, 0.2 * budget) >= -0.05``."""
    margins = [v - reference for s, v in zip(steps, values) if s >= start]
    return min(margins) if margins else None


def curve_metrics(steps: list[int], values: list[float]) -> dict:
    """final_success, last5_mean, best_success, steps_to_<t> for t in THRESHOLDS, min_after_0.8, last_step."""
    out = {"final_success": values[-1], "last5_mean": statistics.mean(values[-HELD_EVALS:]),
           "best_success": max(values), "last_step": steps[-1]}
    for level in THRESHOLDS:
        out[f"steps_to_{level}"] = steps_to(steps, values, level)
    reached = next((i for i, v in enumerate(values) if v >= 0.8), None)
    out["min_after_0.8"] = min(values[reached:]) if reached is not None else None  # a late collapse shows here
    return out


def heldout_success(record: RunRecord, weights: Optional[str] = None) -> Optional[float]:
    """Held-out success of ``weights`` (default: the deployed weights, :attr:`RunRecord.deployed`, whose
    evals the curve reports); None: not measured."""
    if not record.heldout:
        return None
    sets = record.heldout.get("heldout", {})
    weights = weights or record.deployed
    return sets[weights]["success"] if weights in sets else None


def run_metrics(record: RunRecord) -> dict:
    """The per-run figures of summary.csv (controller_success is the report's to fill in)."""
    steps, values = record.curve()
    out = curve_metrics(steps, values)
    if record.method != "controller" and record.deployed == "best":
        out["final_success"] = float(record.best["success"])  # the handed-over weights' own eval
    out.update(budget=record.config.total_steps if record.config is not None else None,
               heldout_success=heldout_success(record), heldout_live_success=heldout_success(record, "live"),
               heldout_target_success=heldout_success(record, "target"),
               live_last5_mean=statistics.mean(record.curve(LIVE)[1][-HELD_EVALS:]) if record.averaged else None,
               steps_per_s=(record.summary or {}).get("steps_per_second") if record.method != "controller" else None,
               training_steps_per_s=(record.summary or {}).get("training_steps_per_second"),
               cpu=record.meta.get("cpu"), finished=record.finished,
               actor="" if record.method == "controller" else record.deployed)
    if record.method == "controller":
        out["controller_success"] = values[-1]
        for key in ("last5_mean", "best_success", *(f"steps_to_{t}" for t in THRESHOLDS), "min_after_0.8"):
            out[key] = None
    return out
