"""Running an experiment: every declared run through ``rlingua train``, and the controller alone.

``benchmarks/sweep.py EXPERIMENT`` is the command line. Each training run is a child process
``python -m torchrl_rlingua train <the experiment's flags> --out benchmarks/results/<task>/<experiment>/<method>-s<seed>
--no-progress --threads 1`` in the repository, so the trainer records its own command relative to it
(``command.txt``, one line per invocation). A run with ``summary.json`` is finished and skipped; one with a
checkpoint is resumed with ``--resume``; ``stop_after`` stops each after that many steps of this
invocation, ``stop_at`` once it has that many steps in all (both resumable); with ``heldout`` each
training run's last checkpoint is then evaluated on held-out episodes (``rlingua eval RUN --episodes N``,
skipped when heldout.json holds that step). The controller alone is evaluated in this process on the run's
first eval round (``eval_round_seed(seed, 0)``), writing ``eval.csv`` (one row at step 0), ``summary.json``
and ``command.txt``.
"""
from __future__ import annotations

import csv
import json
import os
import shlex
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Optional

from .experiments import Experiment, ExperimentError
from .runs import experiments_dir


def this_checkout_first(root: Path) -> dict:
    """The environment of child runs: ``root``'s ``torchrl_rlingua`` before any installed copy."""
    paths = [str(root), *filter(None, [os.environ.get("PYTHONPATH")])]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(paths)}


def _shown(path: Path, root: Path) -> str:
    """``path`` relative to ``root`` when inside it (how commands are recorded), else absolute."""
    try:
        return str(Path(path).resolve().relative_to(Path(root).resolve()))
    except ValueError:
        return str(Path(path).resolve())


def train_command(exp: Experiment, task: str, method: str, seed: int, out: str, *, stop_after: Optional[int] = None,
                  stop_at: Optional[int] = None, resume: bool = False) -> list[str]:
    cmd = [sys.executable, "-m", "torchrl_rlingua", "train", *exp.train_flags(task, method, seed), "--out", out,
           "--no-progress", "--threads", "1"]
    if stop_after:
        cmd += ["--stop-after", str(stop_after)]
    if stop_at:
        cmd += ["--stop-at", str(stop_at)]
    if resume:
        cmd.append("--resume")
    return cmd


def run_training(exp: Experiment, task: str, method: str, seed: int, out: Path, root: Path,
                 stop_after: Optional[int] = None, stop_at: Optional[int] = None) -> str:
    """One training run, resumed if it has a checkpoint; a message for the sweep's log."""
    if (out / "summary.json").exists():
        return f"{out}: done already"
    resume = (out / "checkpoint" / "manifest.json").exists()
    cmd = train_command(exp, task, method, seed, _shown(out, root), stop_after=stop_after, stop_at=stop_at,
                        resume=resume)
    out.mkdir(parents=True, exist_ok=True)
    started = time.time()
    with open(out / "log.txt", "a") as log:
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=log, text=True, cwd=root,
                              env=this_checkout_first(root))
    if proc.returncode != 0:
        return f"{out}: FAILED (exit {proc.returncode}, see {out / 'log.txt'})"
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    if not summary["finished"]:  # stop_after: no summary.json (the next sweep resumes it)
        (out / "summary.json").unlink(missing_ok=True)
        return f"{out}: stopped at {summary['frames']} steps"
    summary["wall_seconds"] = time.time() - started
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    return f"{out}: success {summary['final_success']:.2f} in {summary['wall_seconds']:.0f} s"


def run_heldout(out: Path, root: Path, episodes: int) -> Optional[str]:
    """``rlingua eval RUN --episodes N`` on a run's last checkpoint, unless heldout.json already holds
    that step; a message for the sweep's log (None: nothing to do)."""
    from ..train.run_dir import load_run

    if not (out / "checkpoint" / "manifest.json").exists():
        return None
    run = load_run(out)
    step = int(float(run.evals[-1]["step"])) if run.evals else None
    if (out / "heldout.json").exists() and json.loads((out / "heldout.json").read_text()).get("step") == step:
        return None
    cmd = [sys.executable, "-m", "torchrl_rlingua", "eval", _shown(out, root), "--episodes", str(episodes),
           "--threads", "1"]
    with open(out / "log.txt", "a") as log:
        proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=log, text=True, cwd=root,
                              env=this_checkout_first(root))
    if proc.returncode != 0:
        return f"{out}: held-out eval FAILED (exit {proc.returncode}, see {out / 'log.txt'})"
    return f"{out}: held-out at {step}: " + "; ".join(line.split(" over ")[0] for line in proc.stdout.splitlines())


def sweep_command(exp: Experiment, root: Path, **only) -> str:
    """The ``benchmarks/sweep.py`` line that (re)runs part of ``exp``, e.g. ``tasks=[T], seeds=[S]``."""
    name = exp.name if exp.path.resolve().parent == experiments_dir(root).resolve() else _shown(exp.path, root)
    args = ["python", "benchmarks/sweep.py", name]
    for key, values in only.items():
        args += [f"--{key}", *map(str, values)]
    return shlex.join(args)


def run_controller_alone(exp: Experiment, task: str, seed: int, out: Path, root: Path) -> str:
    """The controller alone on the run's first eval round: ``eval.csv`` (one row, step 0), ``summary.json``."""
    if (out / "summary.json").exists():
        return f"{out}: done already"
    from ..controllers import ControllerModule, load_task_controller
    from ..envs import make_task_env
    from ..evaluation import eval_round_seed, evaluate_policy

    episodes = exp.eval_episodes[task]
    env = make_task_env(task)
    controller = ControllerModule(load_task_controller(task, variant=exp.controller_variant), env.observation_layout,
                                  env.action_layout)
    result = evaluate_policy(env, controller, episodes, seed=eval_round_seed(seed, 0))  # a run's first eval
    env.close()
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "eval.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["step", "success", "return", "wall_time", "p"])
        writer.writerow([0, result.success_rate, result.mean_return, 0.0, 1.0])
    (out / "summary.json").write_text(json.dumps({"final_success": result.success_rate, "episodes": episodes}))
    with open(out / "command.txt", "a") as f:
        f.write(sweep_command(exp, root, tasks=[task], seeds=[seed], methods=["controller"]) + "\n")
    return f"{out}: controller alone {result.success_rate:.2f}"


def plan(exp: Experiment, tasks=None, seeds=None, methods=None) -> list[tuple[str, str, int]]:
    """The declared runs of ``exp``, narrowed to ``tasks``, ``seeds``, ``methods``; naming one the
    experiment does not declare is an error."""
    for key, given, declared in (("--tasks", tasks, exp.tasks), ("--methods", methods, exp.methods),
                                 ("--seeds", seeds, sorted({s for v in exp.seeds.values() for s in v}))):
        unknown = [x for x in given or [] if x not in declared]
        if unknown:
            raise ExperimentError(f"{exp.path}: {key} {' '.join(map(str, unknown))}: not in the experiment "
                                  f"(it declares {', '.join(map(str, declared))})")
    return [(t, m, s) for t, m, s in exp.runs()
            if (not tasks or t in tasks) and (not seeds or s in seeds) and (not methods or m in methods)]


def run_sweep(exp: Experiment, root: Path, results: Path, *, tasks=None, seeds=None, methods=None, jobs: int = 2,
              stop_after: Optional[int] = None, stop_at: Optional[int] = None, heldout: int = 0,
              log=print) -> list[str]:
    """Run (or resume) the chosen runs of ``exp``, at most ``jobs`` at once; their messages in order.
    ``heldout`` > 0: then that many held-out episodes of each training run's last checkpoint."""
    runs = plan(exp, tasks, seeds, methods)

    def job(run):
        task, method, seed = run
        out = exp.run_dir(results, task, method, seed)
        if method == "controller":
            return run_controller_alone(exp, task, seed, out, root)
        message = run_training(exp, task, method, seed, out, root, stop_after, stop_at)
        measured = run_heldout(out, root, heldout) if heldout > 0 and "FAILED" not in message else None
        return message if measured is None else f"{message}\n{measured}"

    messages = []
    with ThreadPoolExecutor(max_workers=max(jobs, 1)) as pool:
        for message in pool.map(job, runs):
            log(message)
            messages.append(message)
    return messages
