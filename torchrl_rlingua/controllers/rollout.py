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
import os
import sys
from typing import Callable, Optional

import numpy as np

from ..envs.panda_layouts import PANDA_ACTION_LAYOUTS, PANDA_OBSERVATION_LAYOUTS, canonical_task
from .episodes import ControllerReport, run_controller_episodes

__all__ = ["ControllerReport", "evaluate_controller", "is_rlbench_task"]

#: An object whose centre falls below this height (m; the table top is z = 0) is off the table.
OFF_TABLE_Z = -0.05
#: An object that moved less than this (m) horizontally over a whole episode counts as never moved
#: (horizontally, because some objects spawn a little above the table and drop at the start).
MOVED_TOL = 0.01
#: An object whose centre rose this much (m) above the lowest height it had had counts as lifted.
LIFTED_TOL = 0.02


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
    layout = PANDA_OBSERVATION_LAYOUTS[task]
    make_kwargs = {} if max_steps is None else {"max_episode_steps": int(max_steps)}
    with _quiet_stdout_fd():
        env = gym.make(f"{task}-v3", **make_kwargs)
    return run_controller_episodes(task, env, layout, PANDA_ACTION_LAYOUTS[task], controller,
                                   _PandaTracker(layout.names), lambda info: bool(info.get("is_success", False)),
                                   episodes=episodes, seed=seed)


class _PandaTracker:
    """Distances to targets, and whether each object moved, was lifted or fell off the table."""

    def __init__(self, names: tuple):
        self.pairs, self.object_target = _position_pairs(names)
        self.objects = [o for o, _ in self.object_target]
        self.has_fingers = "gripper_finger_distance" in names

    def start(self, inputs: dict) -> None:
        self.start_positions = {o: inputs[o].copy() for o in self.objects}
        self.min_dist = {(o, t): float(np.linalg.norm(inputs[o] - inputs[t])) for o, t in self.object_target}
        self.max_lift = {o: 0.0 for o in self.objects}
        self.lowest = {o: float(inputs[o][2]) for o in self.objects}

    def observe(self, inputs: dict) -> None:
        for o, t in self.object_target:
            self.min_dist[(o, t)] = min(self.min_dist[(o, t)], float(np.linalg.norm(inputs[o] - inputs[t])))
        for o in self.objects:
            self.lowest[o] = min(self.lowest[o], float(inputs[o][2]))
            self.max_lift[o] = max(self.max_lift[o], float(inputs[o][2]) - self.lowest[o])

    def diagnose(self, inputs: dict) -> dict:
        diag = {}
        for a, b in self.pairs:
            diag[f"final_dist/{_short(a)}-{_short(b)}"] = float(np.linalg.norm(inputs[a] - inputs[b]))
        for (o, t), d in self.min_dist.items():
            diag[f"min_dist/{_short(o)}-{_short(t)}"] = d
        for o in self.objects:
            moved = float(np.linalg.norm(inputs[o][:2] - self.start_positions[o][:2]))
            diag[f"frac_never_moved/{_short(o)}"] = float(moved < MOVED_TOL)
            if self.has_fingers:
                diag[f"frac_lifted/{_short(o)}"] = float(self.max_lift[o] > LIFTED_TOL)
            diag[f"frac_off_table/{_short(o)}"] = float(inputs[o][2] < OFF_TABLE_Z)
        return diag


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description="Evaluate a task's rule-based controller (the shipped one by default).")
    parser.add_argument("task", help="PandaReach, PandaPush, PandaPickAndPlace, PandaSlide, PandaStack or an "
                                     "RLBench-like task (push_button, open_drawer, ...)")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=None)
    parser.add_argument("--controller", default=None, help="a controller .py file (loaded sandboxed) instead of the shipped one")
    args = parser.parse_args(argv)

    from ..envs import load_task_controller

    task = args.task if is_rlbench_task(args.task) else canonical_task(args.task)
    controller = load_task_controller(args.task, args.controller)
    report = evaluate_controller(task, controller, episodes=args.episodes, seed=args.seed, max_steps=args.max_steps)
    print(report.summary())
    if report.first_error:
        print("first controller error:\n" + report.first_error)


if __name__ == "__main__":
    main()
