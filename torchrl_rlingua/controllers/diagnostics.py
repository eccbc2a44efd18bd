"""Failure diagnostics of a controller's episodes: where it stalled, what it moved, what it dropped.

A tracker follows one episode through the named inputs (``start`` after reset, ``observe`` after
every step) and, for a failed episode, ``diagnose`` returns ``{name: float}``; the evaluator
averages them over the failed episodes. :func:`tracker_for` picks the tracker a task's spec asks for.
"""
from __future__ import annotations

import numpy as np

from ..tasks import TaskSpec

#: An object whose centre falls this far (m) below the table top is off the table.
OFF_TABLE_DROP = 0.05
#: An object that moved less than this (m) horizontally over a whole episode counts as never moved
#: (horizontally, because some objects spawn a little above the table and drop at the start).
GOAL_MOVED_TOL = 0.01
#: An object whose centre rose this much (m) above the lowest height it had had counts as lifted.
LIFTED_TOL = 0.02


#: moved less than this (m) over the whole episode: never moved (object-role tracker)
ROLE_MOVED_TOL = 0.005


def is_place_name(name: str) -> bool:
    """Whether an input names a place in the world (``gripper_position``, ``object_position``, ...),
    not an offset between two places (``object_relative_position``, Fetch's object - gripper)."""
    return name.endswith("_position") and not name.endswith("_relative_position")


def _position_pairs(names: tuple) -> tuple[list, list]:
    """(distance pairs to report, (object, target) pairs) from the layout's position names."""
    positions = [n for n in names if is_place_name(n)]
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


class GoalPositionTracker:
    """Distances to targets, and whether each object moved, was lifted or fell off the table.

    For tasks whose layout names ``object*_position`` and ``target*_position`` inputs (panda-gym,
    Fetch): ``final_dist/A-B``, ``min_dist/OBJ-TARGET``, ``frac_never_moved/OBJ``,
    ``frac_lifted/OBJ`` (with fingers), ``frac_off_table/OBJ``.
    """

    def __init__(self, names: tuple, table_height: float = 0.0):
        self.table_height = float(table_height)
        self.pairs, self.object_target = _position_pairs(names)
        self.objects = [o for o, _ in self.object_target]
        self.has_fingers = "gripper_finger_distance" in names or "gripper_fingers" in names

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
            diag[f"frac_never_moved/{_short(o)}"] = float(moved < GOAL_MOVED_TOL)
            if self.has_fingers:
                diag[f"frac_lifted/{_short(o)}"] = float(self.max_lift[o] > LIFTED_TOL)
            diag[f"frac_off_table/{_short(o)}"] = float(inputs[o][2] < self.table_height - OFF_TABLE_DROP)
        return diag


class ObjectRoleTracker:
    """How the manipulated object ``M`` moved, and how close the gripper and ``M``'s goal came to it.

    For tasks with ``object_roles = (M, G or None, place)`` (the RLBench-like tasks): ``final_dist/gripper-<obj>`` for every observed object, ``min_dist/gripper-M``,
    ``moved/M``, ``max_rise/M``, ``frac_never_moved/M``, ``frac_off_table/M``, ``final_dist/M-G``
    (horizontal) and, for place tasks, ``min_dist/M-G``; ``frac_ended_closed``.
    """

    def __init__(self, roles: tuple, names: tuple, table_height: float = 0.8):
        self.table_height = float(table_height)
        self.objects = [n[: -len("_position")] for n in names if n.endswith("_position") and n != "gripper_position"]
        self.main, self.goal, self.place = roles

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
            diag[f"frac_never_moved/{main}"] = float(self.max_moved < ROLE_MOVED_TOL)
            diag[f"frac_off_table/{main}"] = float(p[2] < self.table_height - OFF_TABLE_DROP)
            if goal:
                diag[f"final_dist/{main}-{goal}"] = float(np.linalg.norm(p[:2] - inputs[f"{goal}_position"][:2]))
                if self.place:
                    diag[f"min_dist/{main}-{goal}"] = self.min_goal
        diag["frac_ended_closed"] = float(inputs["gripper_open"][0] < 0.5)
        return diag


def tracker_for(spec: TaskSpec):
    """The tracker of a task: by object roles when the spec declares them, else by goal positions."""
    names = spec.observations.names
    if spec.object_roles is not None:
        return ObjectRoleTracker(tuple(spec.object_roles), names, spec.table_height)
    return GoalPositionTracker(names, spec.table_height)
