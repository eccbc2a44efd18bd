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

import traceback
from typing import Callable, Optional

import numpy as np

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
                                max_steps: Optional[int] = None):
    """Run ``controller`` alone for ``episodes`` seeded episodes of the RLBench-like ``task``.

    Returns a :class:`torchrl_rlingua.controllers.rollout.ControllerReport` (``max_steps``: the
    episode horizon; ``None`` keeps the task's).
    """
    from ..envs.robosuite_tasks import RLBENCH_ACTION_LAYOUT, RLBENCH_OBSERVATION_LAYOUTS, make_gym_env
    from .rollout import ControllerReport, _check_action, _ControllerCall

    layout = RLBENCH_OBSERVATION_LAYOUTS[task]
    names = layout.names
    call = _ControllerCall(controller, names)
    objects = [n[: -len("_position")] for n in names if n.endswith("_position") and n != "gripper_position"]
    main, goal, place = RLBENCH_OBJECT_ROLES.get(task, (objects[0] if objects else None, None, False))
    env = make_gym_env(task, **({} if max_steps is None else {"horizon": int(max_steps)}))

    successes, lengths, seeds, notes = [], [], [], []
    errors, error_episodes, first_error = 0, [], None
    per_failure: list = []
    try:
        for i in range(episodes):
            ep_seed = seed + i
            seeds.append(ep_seed)
            obs, _ = env.reset(seed=ep_seed)
            inputs = layout.extract_numpy(obs)
            start = inputs[f"{main}_position"].copy() if main else None
            max_moved = max_rise = 0.0
            min_grip = float(np.linalg.norm(inputs["gripper_position"] - start)) if main else 0.0
            min_goal = (float(np.linalg.norm(start[:2] - inputs[f"{goal}_position"][:2]))
                        if main and goal else 0.0)
            success, steps, error = False, 0, call.problem
            while error is None:
                try:
                    action = _check_action(call(inputs), RLBENCH_ACTION_LAYOUT.dim)
                except Exception:  # the controller's own bug: record it, end the episode
                    error = traceback.format_exc()
                    break
                obs, _, terminated, truncated, info = env.step(
                    RLBENCH_ACTION_LAYOUT.to_normalized(action).astype(np.float32))
                steps += 1
                inputs = layout.extract_numpy(obs)
                if main:
                    p = inputs[f"{main}_position"]
                    max_moved = max(max_moved, float(np.linalg.norm(p - start)))
                    max_rise = max(max_rise, float(p[2] - start[2]))
                    min_grip = min(min_grip, float(np.linalg.norm(inputs["gripper_position"] - p)))
                    if goal:
                        min_goal = min(min_goal, float(np.linalg.norm(p[:2] - inputs[f"{goal}_position"][:2])))
                if bool(np.asarray(info.get("success", False)).reshape(-1)[0]):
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
                g = inputs["gripper_position"]
                for o in objects:
                    diag[f"final_dist/gripper-{o}"] = float(np.linalg.norm(g - inputs[f"{o}_position"]))
                if main:
                    p = inputs[f"{main}_position"]
                    diag[f"min_dist/gripper-{main}"] = min_grip
                    diag[f"moved/{main}"] = float(np.linalg.norm(p - start))
                    diag[f"max_rise/{main}"] = max_rise
                    diag[f"frac_never_moved/{main}"] = float(max_moved < MOVED_TOL)
                    diag[f"frac_off_table/{main}"] = float(p[2] < TABLE_TOP_Z - OFF_TABLE_DROP)
                    if goal:
                        diag[f"final_dist/{main}-{goal}"] = float(np.linalg.norm(p[:2] - inputs[f"{goal}_position"][:2]))
                        if place:
                            diag[f"min_dist/{main}-{goal}"] = min_goal
                diag["frac_ended_closed"] = float(inputs["gripper_open"][0] < 0.5)
                per_failure.append(diag)
                finals = ", ".join(f"{k.split('/', 1)[1]}={v:.3f}" for k, v in diag.items()
                                   if k.startswith("final_dist/"))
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
        task=task, episodes=len(successes), success_rate=float(sum(successes)) / n,
        mean_episode_length=float(np.mean(lengths)) if lengths else 0.0, successes=successes,
        episode_lengths=lengths, seeds=seeds, diagnostics=diagnostics, controller_errors=errors,
        first_error=first_error, error_episodes=error_episodes, failure_notes=notes,
    )
