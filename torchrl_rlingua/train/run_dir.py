"""A run's folder: what it was (config, preset, versions, command) and what it measured (evals, summary).

    <out>/config.json        the resolved TrainConfig
    <out>/run.json           preset and its sources, package version, git commit, CPU, torch/torchrl versions
    <out>/command.txt        the command lines that ran it, one per invocation (appended on resume)
    <out>/progress.json      evals so far, update count, wall time (written with each checkpoint)
    <out>/eval.csv           step, success, return, wall_time, p[, success_online][, success_final, success_ever]
    <out>/summary.json       final figures (a finished run)
    <out>/checkpoint/        TorchRL checkpoint (networks, optimisers, buffers, collector, RNG)
    <out>/best_actor.pt      the best weights so far (``keep_best``; :mod:`.best_weights`)
    <out>/logs/scalars/...   the logger's scalars (CSV logger), learning_curve.png

:func:`load_run` reads one back: its config, evals and summary, and its trained actors.
"""
from __future__ import annotations

import csv
import json
import os
import platform
import shlex
import subprocess
import sys
import time
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Optional

from ..atomic_files import write_text_atomic
from .config import UNSAVED_BEFORE, ConfigError, TrainConfig, field_type, replay_capacity


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else the platform's processor string."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def git_commit() -> Optional[dict]:
    """``{"commit", "dirty"}`` of the checkout the package is imported from, or None outside one."""
    try:
        root = Path(__file__).resolve().parents[2]
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                                timeout=10)
        if commit.returncode != 0:
            return None
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10)
        return {"commit": commit.stdout.strip(), "dirty": bool(dirty.stdout.strip())}
    except (OSError, subprocess.SubprocessError):
        return None


def relative_command(argv: list[str]) -> str:
    """``argv`` as one shell line, with paths inside the current directory made relative to it."""
    cwd = Path.cwd().resolve()

    def rel(arg: str) -> str:
        if os.path.isabs(arg):
            try:
                return str(Path(arg).resolve().relative_to(cwd))
            except ValueError:
                return arg
        return arg

    return shlex.join(rel(a) for a in argv)


class RunDir:
    """The files of one run (see the module docstring)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    checkpoint = property(lambda self: self.path / "checkpoint")
    logs = property(lambda self: self.path / "logs")

    def write_metadata(self, resolved, argv: Optional[list[str]] = None) -> None:
        """config.json, run.json, and one more line of command.txt."""
        from .. import __version__

        self.path.mkdir(parents=True, exist_ok=True)
        (self.path / "config.json").write_text(json.dumps(resolved.config.to_dict(), indent=2))
        import torch
        import torchrl

        meta = {**resolved.to_dict(), "replay_capacity": resolved.replay_capacity, "version": __version__,
                "git": git_commit(), "cpu": cpu_model(), "python": platform.python_version(), "torch": torch.__version__, "torchrl": torchrl.__version__,
                "started": time.strftime("%Y-%m-%dT%H:%M:%S")}
        (self.path / "run.json").write_text(json.dumps(meta, indent=2))
        line = relative_command(argv if argv is not None else ["rlingua", "train", *sys.argv[1:]])
        with open(self.path / "command.txt", "a") as f:
            f.write(line + "\n")

    def read_progress(self) -> dict:
        return json.loads((self.path / "progress.json").read_text())

    def write_progress(self, progress: dict) -> None:
        write_text_atomic(self.path / "progress.json", json.dumps(progress))

    def write_eval_csv(self, evals: list[dict]) -> Path:
        keys = ["step", "success", "return", "wall_time", "p"]
        keys += [k for k in ("success_online", "success_target", "success_final", "success_ever", "trust")
                 if any(k in e for e in evals)]
        path = self.path / "eval.csv"
        with open(path, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(evals)
        return path

    def write_summary(self, summary: dict) -> None:
        write_text_atomic(self.path / "summary.json", json.dumps(summary, indent=2))


# Flags of the train script before TrainConfig, as their config.json holds them.
_OLD_KEYS = {"no_progress": ("progress", lambda v: not v), "no_controller": ("method", lambda v: "td3" if v else "rlingua")}


def config_from_json(data: dict) -> TrainConfig:
    """A :class:`TrainConfig` from a run's config.json (also one written before TrainConfig existed)."""
    data = {**UNSAVED_BEFORE, **data}
    for old, (new, fn) in _OLD_KEYS.items():
        if old in data:
            data[new] = fn(data.pop(old))
    names = {f.name for f in fields(TrainConfig)}
    optional = {name for name in names if field_type(TrainConfig, name)[1]}
    return TrainConfig(**{k: v for k, v in data.items() if k in names and (v is not None or k in optional)})


@dataclass
class Run:
    """A run read back from its folder (:func:`load_run`)."""

    path: Path
    config: TrainConfig
    meta: dict = field(default_factory=dict)
    evals: list = field(default_factory=list)
    summary: Optional[dict] = None

    @property
    def finished(self) -> bool:
        return self.summary is not None

    @property
    def replay_capacity(self) -> int:
        """Transitions each of its replay buffers holds (runs from before run.json recorded it were
        capped at their total_steps)."""
        return replay_capacity(self.config, self.meta)

    @property
    def best(self) -> Optional[dict]:
        """``{"step", "weights", "score", "success"}`` of the weights kept as the run's best (``keep_best``), else None."""
        return best_meta(self.path, self.summary)

    @property
    def deployed(self) -> str:
        """The weight set the run hands over (``"average"``, ``"live"``, ``"target"`` or ``"best"``; :func:`.evaluator.deployed_weights`)."""
        from .evaluator import deployed_weights

        return deployed_weights(self.evals, best=self.best)

    def make_env(self, seed: Optional[int] = None, **kwargs):
        from .builders import make_env

        return make_env(self.config, seed=seed, **kwargs)

    def load_actor(self, env=None) -> tuple:
        """``(actor, weights)``: a CPU actor module and its weight sets from the last checkpoint,
        ``{"live", "target"[, "average"][, "best"]: TensorDict}`` on the CPU (apply one with
        ``weights[k].to_module(actor)``; ``best``: ``best_actor.pt``, :attr:`best`)."""
        from tensordict import TensorDict
        from torchrl.checkpoint import Checkpoint

        from ..averaging import WeightAverage
        from .best_weights import load_best_weights
        from .builders import make_loss, make_networks

        env = env or self.make_env()
        nets = make_networks(self.config, env)
        loss, _ = make_loss(self.config, nets.actor, nets.critic, env)
        components = {"loss": loss}
        if nets.normalizer is not None:
            components["normalizer"] = nets.normalizer
        if self.config.eval_average:
            components["actor_average"] = WeightAverage(TensorDict.from_module(nets.actor), self.config.eval_average)
        Checkpoint(**components).load(self.path / "checkpoint", components=list(components))
        weights = {"live": loss.actor_network_params.data, "target": loss.target_actor_network_params.data}
        if "actor_average" in components:
            weights["average"] = components["actor_average"].average.data
        best, _ = load_best_weights(self.path)
        if best is not None:
            weights["best"] = best
        return nets.acting_actor, {name: w.to("cpu") for name, w in weights.items()}


def best_meta(path: Path, summary: Optional[dict]) -> Optional[dict]:
    """The ``best`` entry of a run folder's summary.json, else of its progress.json (a stopped run), else None."""
    if summary is not None:
        return summary.get("best")
    progress = Path(path) / "progress.json"
    return read_run_json(progress).get("best") if progress.exists() else None


class RunFolderError(ConfigError):
    """A run folder whose files cannot be read (a truncated or hand-edited JSON file)."""


def read_run_json(path: Path) -> dict:
    """A JSON file of a run folder; :class:`RunFolderError` (one line) if it does not parse."""
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise RunFolderError(f"{path} is not valid JSON ({err}): the run folder is damaged") from None


def load_run(run_dir: str | Path) -> Run:
    """Read a run's folder: config, metadata, evals (eval.csv, else the last checkpoint's progress) and summary."""
    path = Path(run_dir)
    if not (path / "config.json").exists():
        raise FileNotFoundError(f"{path} is not a run folder (no config.json)")
    config = config_from_json(read_run_json(path / "config.json"))
    meta = read_run_json(path / "run.json") if (path / "run.json").exists() else {}
    if (path / "eval.csv").exists():
        with open(path / "eval.csv") as f:
            evals = list(csv.DictReader(f))
    elif (path / "progress.json").exists():
        evals = read_run_json(path / "progress.json")["evals"]
    else:
        evals = []
    summary = read_run_json(path / "summary.json") if (path / "summary.json").exists() else None
    return Run(path=path, config=config, meta=meta, evals=evals, summary=summary)
