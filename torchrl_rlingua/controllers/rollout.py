"""Run a rule-based controller alone in a raw panda-gym v3 env and report how it does.

(:func:`evaluate_controller` is also the entry point for the RLBench-like robosuite tasks,
``"push_button"``, ...: it hands them to :mod:`torchrl_rlingua.controllers.rlbench_rollout`, which
returns the same :class:`ControllerReport`. The rest of this docstring is about panda-gym.)

The controller is a plain function of *named* inputs (see
:data:`torchrl_rlingua.envs.panda_layouts.PANDA_OBSERVATION_LAYOUTS`) returning a physical action
(metres of end-effector displacement, plus a finger-width change for the tasks with a gripper).
:func:`evaluate_controller` decodes each observation, calls the controller with only the inputs
its signature names (a ``**kwargs`` controller gets all of them), converts the result with
:data:`~torchrl_rlingua.envs.panda_layouts.PANDA_ACTION_LAYOUTS` and steps the env. Episode ``i``
is reset with seed ``seed + i``, so a report is reproducible and a failing seed can be replayed.

A controller that raises, or returns an action of the wrong shape or with non-finite values, does
not crash the evaluation: the episode ends there as a failure and the report keeps the count and
the first traceback. The report's diagnostics (final distances on the failed episodes, how close
the object(s) ever came to the target(s), whether they were moved, lifted or dropped off the table)
are meant as feedback, e.g. for an LLM that is revising a candidate controller.

Command line::

    python -m torchrl_rlingua.controllers.rollout PandaPush --episodes 100
    python -m torchrl_rlingua.controllers.rollout push_button --episodes 20
"""
from __future__ import annotations

import argparse
import contextlib
import inspect
import os
import sys
import traceback
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from ..envs.panda_layouts import PANDA_ACTION_LAYOUTS, PANDA_OBSERVATION_LAYOUTS, canonical_task

#: An object whose centre falls below this height (m; the table top is z = 0) is off the table.
OFF_TABLE_Z = -0.05
#: An object that moved less than this (m) horizontally over a whole episode counts as never moved
#: (horizontally, because some objects spawn a little above the table and drop at the start).
MOVED_TOL = 0.01
#: An object whose centre rose this much (m) above the lowest height it had had counts as lifted.
LIFTED_TOL = 0.02


@dataclass
class ControllerReport:
    """What :func:`evaluate_controller` measured.

    Attributes:
        task: canonical task name, e.g. ``"PandaPush"``.
        episodes: number of episodes run; ``seeds[i]`` reset episode ``i``.
        success_rate: fraction of episodes where ``info["is_success"]`` was true at some step.
        mean_episode_length: mean number of env steps per episode (episodes end on success).
        successes: per-episode success flags.
        episode_lengths: per-episode step counts.
        seeds: per-episode reset seeds.
        diagnostics: means over the *failed* episodes (empty when none failed):
            ``final_dist/A-B`` (distance between named positions A and B at the last step),
            ``min_dist/OBJ-TARGET`` (closest the object came to its target during the episode),
            ``frac_never_moved/OBJ``, ``frac_lifted/OBJ`` (gripper tasks) and
            ``frac_off_table/OBJ`` (fractions of failed episodes).
        controller_errors: episodes cut short because the controller raised or returned a bad
            action (wrong shape, non-finite values).
        first_error: text (traceback or message) of the first such error, else ``None``.
        error_episodes: indices of those episodes.
        failure_notes: one line per failed episode (seed and final distances), for replaying.
    """

    task: str
    episodes: int
    success_rate: float
    mean_episode_length: float
    successes: list = field(default_factory=list)
    episode_lengths: list = field(default_factory=list)
    seeds: list = field(default_factory=list)
    diagnostics: dict = field(default_factory=dict)
    controller_errors: int = 0
    first_error: Optional[str] = None
    error_episodes: list = field(default_factory=list)
    failure_notes: list = field(default_factory=list)

    @property
    def failed_seeds(self) -> list:
        return [s for s, ok in zip(self.seeds, self.successes) if not ok]

    def summary(self, max_failures: int = 5) -> str:
        """A short human-readable account (a few lines)."""
        lines = [
            f"{self.task}: success {self.success_rate:.2f} over {self.episodes} episodes "
            f"(seeds {self.seeds[0] if self.seeds else '-'}..{self.seeds[-1] if self.seeds else '-'}), "
            f"mean episode length {self.mean_episode_length:.1f}"
        ]
        if self.diagnostics:
            diag = ", ".join(f"{k}={v:.3f}" for k, v in self.diagnostics.items())
            lines.append(f"failed episodes: {diag}")
        if self.failure_notes:
            shown = "; ".join(self.failure_notes[:max_failures])
            more = len(self.failure_notes) - max_failures
            lines.append(f"failures: {shown}" + (f"; ... {more} more" if more > 0 else ""))
        if self.controller_errors:
            first = (self.first_error or "").strip().splitlines()
            lines.append(
                f"controller errors in {self.controller_errors} episode(s); first: "
                + (first[-1] if first else "?")
            )
        return "\n".join(lines)


class _ControllerCall:
    """Works out, once, which named inputs a controller takes and how to pass them."""

    def __init__(self, controller: Callable, names: tuple):
        self.controller = controller
        self.names = names
        self.positional: list = []
        self.keyword: list = []
        self.take_all = False
        self.problem: Optional[str] = None
        try:
            params = inspect.signature(controller).parameters.values()
        except (TypeError, ValueError) as err:  # builtins without a signature
            self.problem = f"cannot inspect the controller's signature: {err}"
            return
        unknown = []
        for p in params:
            if p.kind is p.VAR_KEYWORD:
                self.take_all = True
            elif p.kind is p.VAR_POSITIONAL:
                continue
            elif p.name in names:
                (self.positional if p.kind is p.POSITIONAL_ONLY else self.keyword).append(p.name)
            elif p.default is p.empty:
                unknown.append(p.name)
        if unknown:
            self.problem = (
                f"controller asks for unknown input(s) {unknown}; this task provides {list(names)}"
            )

    def __call__(self, inputs: dict):
        args = [inputs[n].copy() for n in self.positional]
        if self.take_all:
            kwargs = {n: v.copy() for n, v in inputs.items() if n not in self.positional}
        else:
            kwargs = {n: inputs[n].copy() for n in self.keyword}
        return self.controller(*args, **kwargs)


def _position_pairs(names: tuple) -> tuple[list, list]:
    """(distance pairs to report, (object, target) pairs) from the layout's position names."""
    positions = [n for n in names if n.endswith("_position")]
    objects = [n for n in positions if n.startswith("object")]
    targets = [n for n in positions if n.startswith("target")]
    pairs, object_target = [], []
    if "gripper_position" in positions:
        pairs += [("gripper_position", o) for o in objects]
    for t in targets:
        obj = "object" + t[len("target"):]  # target1_position -> object1_position
        if obj in objects:
            object_target.append((obj, t))
            pairs.append((obj, t))
        elif "gripper_position" in positions:
            pairs.append(("gripper_position", t))
    return pairs, object_target


def _short(name: str) -> str:
    return name[: -len("_position")] if name.endswith("_position") else name


@contextlib.contextmanager
def _quiet_stdout_fd():
    """Silence the ``argv[0]=...`` lines pybullet's C code prints when an env connects."""
    try:
        sys.stdout.flush()
        saved = os.dup(1)
        devnull = os.open(os.devnull, os.O_WRONLY)
    except (OSError, ValueError, AttributeError):  # no real fd 1 (unusual embeddings)
        yield
        return
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


def _check_action(action, dim: int) -> np.ndarray:
    try:
        action = np.asarray(action, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"controller returned {type(action).__name__}, not a numeric array: {err}") from err
    if action.shape != (dim,):
        raise ValueError(f"controller returned an action of shape {action.shape}; expected ({dim},)")
    if not np.all(np.isfinite(action)):
        raise ValueError(f"controller returned non-finite values: {action.tolist()}")
    return action


def is_rlbench_task(task: str) -> bool:
    """True for the RLBench-like robosuite task names (``"push_button"``, ...)."""
    from .rlbench import _TASKS

    return task in _TASKS


def evaluate_controller(
    task: str,
    controller: Callable,
    *,
    episodes: int = 100,
    seed: int = 0,
    max_steps: Optional[int] = None,
) -> ControllerReport:
    """Run ``controller`` alone for ``episodes`` seeded episodes of ``{task}-v3``.

    Args:
        task: a panda-gym task (``"PandaPush"``, ``"PandaPush-v3"`` or ``"push"``), or an RLBench-like
            robosuite task (``"push_button"``, ...; evaluated by
            :func:`torchrl_rlingua.controllers.rlbench_rollout.evaluate_rlbench_controller`).
        controller: ``f(<named inputs>) -> physical action``; see the module docstring.
        episodes: how many episodes; episode ``i`` is reset with seed ``seed + i``.
        seed: first reset seed.
        max_steps: episode step limit; ``None`` keeps panda-gym's (50, or 100 for Stack) or the
            RLBench-like task's horizon.

    Returns:
        a :class:`ControllerReport`.
    """
    if is_rlbench_task(task):
        from .rlbench_rollout import evaluate_rlbench_controller

        return evaluate_rlbench_controller(task, controller, episodes=episodes, seed=seed, max_steps=max_steps)
    import gymnasium as gym
    import panda_gym  # noqa: F401  (registers the Panda*-v3 envs)

    task = canonical_task(task)
    obs_layout = PANDA_OBSERVATION_LAYOUTS[task]
    act_layout = PANDA_ACTION_LAYOUTS[task]
    names = obs_layout.names
    call = _ControllerCall(controller, names)
    pairs, object_target = _position_pairs(names)
    objects = [o for o, _ in object_target]
    has_fingers = "gripper_finger_distance" in names

    make_kwargs = {} if max_steps is None else {"max_episode_steps": int(max_steps)}
    with _quiet_stdout_fd():
        env = gym.make(f"{task}-v3", **make_kwargs)

    successes, lengths, seeds, notes = [], [], [], []
    errors, error_episodes, first_error = 0, [], None
    per_failure: list = []  # diagnostics dict of each failed episode
    try:
        for i in range(episodes):
            ep_seed = seed + i
            seeds.append(ep_seed)
            obs, _ = env.reset(seed=ep_seed)
            inputs = obs_layout.extract_numpy(obs)
            start = {o: inputs[o].copy() for o in objects}
            min_dist = {(o, t): float(np.linalg.norm(inputs[o] - inputs[t])) for o, t in object_target}
            max_lift = {o: 0.0 for o in objects}
            lowest = {o: float(inputs[o][2]) for o in objects}
            success, steps, error = False, 0, None
            if call.problem is not None:
                error = call.problem
            while error is None:
                try:
                    action = _check_action(call(inputs), act_layout.dim)
                except Exception:  # the controller's own bug: record it, end the episode
                    error = traceback.format_exc()
                    break
                normalized = act_layout.to_normalized(action).astype(np.float32)
                obs, _, terminated, truncated, info = env.step(normalized)
                steps += 1
                inputs = obs_layout.extract_numpy(obs)
                for o, t in object_target:
                    min_dist[(o, t)] = min(min_dist[(o, t)], float(np.linalg.norm(inputs[o] - inputs[t])))
                for o in objects:
                    lowest[o] = min(lowest[o], float(inputs[o][2]))
                    max_lift[o] = max(max_lift[o], float(inputs[o][2]) - lowest[o])
                if info.get("is_success", False):
                    success = True
                if terminated or truncated:
                    break
            if error is not None:
                errors += 1
                error_episodes.append(i)
                first_error = first_error or error
            successes.append(bool(success))
            lengths.append(steps)
            if not success:
                diag = {}
                for a, b in pairs:
                    diag[f"final_dist/{_short(a)}-{_short(b)}"] = float(np.linalg.norm(inputs[a] - inputs[b]))
                for (o, t), d in min_dist.items():
                    diag[f"min_dist/{_short(o)}-{_short(t)}"] = d
                for o in objects:
                    moved = float(np.linalg.norm(inputs[o][:2] - start[o][:2]))
                    diag[f"frac_never_moved/{_short(o)}"] = float(moved < MOVED_TOL)
                    if has_fingers:
                        diag[f"frac_lifted/{_short(o)}"] = float(max_lift[o] > LIFTED_TOL)
                    diag[f"frac_off_table/{_short(o)}"] = float(inputs[o][2] < OFF_TABLE_Z)
                per_failure.append(diag)
                finals = ", ".join(
                    f"{k.split('/', 1)[1]}={v:.3f}" for k, v in diag.items() if k.startswith("final_dist/")
                )
                why = " (controller error)" if error is not None else ""
                notes.append(f"seed {ep_seed}{why}: {finals}")
    finally:
        env.close()

    diagnostics = {}
    if per_failure:
        for key in per_failure[0]:
            diagnostics[key] = float(np.mean([d[key] for d in per_failure]))
    n = max(len(successes), 1)
    return ControllerReport(
        task=task,
        episodes=len(successes),
        success_rate=float(sum(successes)) / n,
        mean_episode_length=float(np.mean(lengths)) if lengths else 0.0,
        successes=successes,
        episode_lengths=lengths,
        seeds=seeds,
        diagnostics=diagnostics,
        controller_errors=errors,
        first_error=first_error,
        error_episodes=error_episodes,
        failure_notes=notes,
    )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description="Evaluate the shipped rule-based controller of a task.")
    parser.add_argument("task", help="PandaReach, PandaPush, PandaPickAndPlace, PandaSlide, PandaStack or an "
                                     "RLBench-like task (push_button, open_drawer, ...)")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=None)
    args = parser.parse_args(argv)

    if is_rlbench_task(args.task):
        from .rlbench import RLBENCH_CONTROLLERS

        task, controller = args.task, RLBENCH_CONTROLLERS[args.task]
    else:
        from .panda import PANDA_CONTROLLERS

        task = canonical_task(args.task)
        controller = PANDA_CONTROLLERS[task]
    report = evaluate_controller(task, controller, episodes=args.episodes, seed=args.seed, max_steps=args.max_steps)
    print(report.summary())
    if report.first_error:
        print("first controller error:\n" + report.first_error)


if __name__ == "__main__":
    main()
