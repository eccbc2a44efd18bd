"""Run a rule-based controller alone in an RLBench-like robosuite task and report how it does.

The sibling of the panda-gym evaluation in :mod:`torchrl_rlingua.controllers.rollout`; call it
through :func:`torchrl_rlingua.controllers.rollout.evaluate_controller` (the one entry point, which
dispatches on the task name). The controller is a function of the task's *named* inputs
(:data:`torchrl_rlingua.envs.robosuite_tasks.RLBENCH_OBSERVATION_LAYOUTS`: ``gripper_position``,
``gripper_euler``, ``gripper_open``, ``<object>_position``, ``<object>_euler``) returning the 7-D
physical action ``[dx, dy, dz, droll, dpitch, dyaw, gripper]`` (metres, radians, +1 open / -1 close),
which :data:`~torchrl_rlingua.envs.robosuite_tasks.RLBENCH_ACTION_LAYOUT` normalizes and clips.
Episode ``i`` of ``make_gym_env(task)`` is reset with seed ``seed + i``; success is the env's
``info["success"]`` (the episode ends on it).

A controller that raises, or returns an action of the wrong shape or with non-finite values, ends its
episode as a failure without stopping the evaluation (the report counts it and keeps the first
traceback). The diagnostics (means over the failed episodes) are meant as feedback for an LLM
revising the controller; with ``M`` the task's manipulated object and ``G`` its goal/holder object
(:data:`RLBENCH_OBJECT_ROLES`):

* ``final_dist/gripper-<obj>`` for every observed object, ``min_dist/gripper-M`` (closest approach);
* ``moved/M`` (how far M's centre ended from where it started, m), ``max_rise/M`` (highest rise of
  its centre above the start, m), ``frac_never_moved/M`` (it never moved 5 mm), ``frac_off_table/M``;
* ``final_dist/M-G`` (horizontal distance, m) and, for place tasks, ``min_dist/M-G``;
* ``frac_ended_closed`` (the fingers were commanded closed at the end).
"""
from __future__ import annotations

from typing import Callable, Optional

import numpy as np

from .episodes import ControllerReport, run_controller_episodes

#: task -> (manipulated object, goal or holder object or None, True when M must end near G)
RLBENCH_OBJECT_ROLES = {
    "push_button": ("button", None, False),
    "open_drawer": ("handle", None, False),
    "close_drawer": ("handle", None, False),
    "put_item_in_container": ("item", "container", True),
    "slide_block_to_target": ("block", "target", True),
    "phone_on_base": ("phone", "base", True),
    "meat_off_grill": ("meat", "mat", True),
    "close_jar": ("lid", "jar", True),
    "take_lid_off_saucepan": ("lid", "saucepan", False),
    "take_usb_out_of_computer": ("usb", "computer", False),
    "unplug_charger": ("charger", "socket", False),
    "take_umbrella_out_of_umbrella_stand": ("umbrella", "stand", False),
}
#: moved less than this (m) over the whole episode: never moved
MOVED_TOL = 0.005
#: centre this far below the table top (m): fell off the table
OFF_TABLE_DROP = 0.05
TABLE_TOP_Z = 0.8


def evaluate_rlbench_controller(task: str, controller: Callable, *, episodes: int = 100, seed: int = 0,
                                max_steps: Optional[int] = None) -> ControllerReport:
    """Run ``controller`` alone for ``episodes`` seeded episodes of the RLBench-like ``task``.

    Returns a :class:`~torchrl_rlingua.controllers.episodes.ControllerReport` (``max_steps``: the
    episode horizon; ``None`` keeps the task's).
    """
    from ..envs.robosuite_tasks import RLBENCH_ACTION_LAYOUT, RLBENCH_OBSERVATION_LAYOUTS, make_gym_env

    layout = RLBENCH_OBSERVATION_LAYOUTS[task]
    env = make_gym_env(task, **({} if max_steps is None else {"horizon": int(max_steps)}))
    return run_controller_episodes(task, env, layout, RLBENCH_ACTION_LAYOUT, controller,
                                   _RLBenchTracker(task, layout.names), _info_success,
                                   episodes=episodes, seed=seed)


def _info_success(info: dict) -> bool:
    return bool(np.asarray(info.get("success", False)).reshape(-1)[0])


class _RLBenchTracker:
    """How the manipulated object ``M`` moved, and how close the gripper and ``M``'s goal came to it."""

    def __init__(self, task: str, names: tuple):
        self.objects = [n[: -len("_position")] for n in names if n.endswith("_position") and n != "gripper_position"]
        self.main, self.goal, self.place = RLBENCH_OBJECT_ROLES.get(
            task, (self.objects[0] if self.objects else None, None, False))

    def start(self, inputs: dict) -> None:
        main, goal = self.main, self.goal
        self.start_position = inputs[f"{main}_position"].copy() if main else None
        self.max_moved = self.max_rise = 0.0
        self.min_grip = float(np.linalg.norm(inputs["gripper_position"] - self.start_position)) if main else 0.0
        self.min_goal = (float(np.linalg.norm(self.start_position[:2] - inputs[f"{goal}_position"][:2]))
                         if main and goal else 0.0)

    def observe(self, inputs: dict) -> None:
        if not self.main:
            return
        p = inputs[f"{self.main}_position"]
        self.max_moved = max(self.max_moved, float(np.linalg.norm(p - self.start_position)))
        self.max_rise = max(self.max_rise, float(p[2] - self.start_position[2]))
        self.min_grip = min(self.min_grip, float(np.linalg.norm(inputs["gripper_position"] - p)))
        if self.goal:
            self.min_goal = min(self.min_goal, float(np.linalg.norm(p[:2] - inputs[f"{self.goal}_position"][:2])))

    def diagnose(self, inputs: dict) -> dict:
        main, goal = self.main, self.goal
        diag = {}
        g = inputs["gripper_position"]
        for o in self.objects:
            diag[f"final_dist/gripper-{o}"] = float(np.linalg.norm(g - inputs[f"{o}_position"]))
        if main:
            p = inputs[f"{main}_position"]
            diag[f"min_dist/gripper-{main}"] = self.min_grip
            diag[f"moved/{main}"] = float(np.linalg.norm(p - self.start_position))
            diag[f"max_rise/{main}"] = self.max_rise
            diag[f"frac_never_moved/{main}"] = float(self.max_moved < MOVED_TOL)
            diag[f"frac_off_table/{main}"] = float(p[2] < TABLE_TOP_Z - OFF_TABLE_DROP)
            if goal:
                diag[f"final_dist/{main}-{goal}"] = float(np.linalg.norm(p[:2] - inputs[f"{goal}_position"][:2]))
                if self.place:
                    diag[f"min_dist/{main}-{goal}"] = self.min_goal
        diag["frac_ended_closed"] = float(inputs["gripper_open"][0] < 0.5)
        return diag
