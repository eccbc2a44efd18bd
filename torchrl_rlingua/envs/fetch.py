"""gymnasium-robotics Fetch tasks (MuJoCo) in the task registry: FetchReach, FetchPush,
FetchPickAndPlace and FetchSlide, the ``-v4`` envs of gymnasium-robotics 1.4.

The 7-DoF Fetch arm is driven through a mocap body: an action ``[dx, dy, dz, grip]`` in
``[-1, 1]`` moves the gripper by ``0.05 * [dx, dy, dz]`` m per control step (20 MuJoCo substeps
of 2 ms: 0.04 s, 25 Hz), its orientation fixed (pointing down). ``grip`` sets both finger
position servos' targets to ``finger joint + grip`` (clipped to ``[0, 0.2]``; each finger joint
ranges over 0..0.05 m): +1 opens, -1 closes. Reach, Push and Slide lock the fingers closed (the
env zeroes their joints every step), so ``grip`` does nothing there; the action stays 4-D.

``observation`` (``fetch_env.py: _get_obs``; the object entries are absent in Reach)::

    0:3    gripper_position          the grip site between the fingertips, world frame (m)
    3:6    object_position           the object's centre (m)
    6:9    object_relative_position  object_position - gripper_position (m)
    9:11   gripper_fingers           the two finger joint positions (m, 0 = closed, 0.05 = open)
    11:14  object_orientation        Euler angles of the object (rad)
    14:17  object_relative_velocity  (object velocity - gripper velocity) * 0.04 s: m per control step
    17:20  object_angular_velocity   object angular velocity * 0.04 s: rad per control step
    20:23  gripper_velocity          gripper velocity * 0.04 s: m per control step
    23:25  gripper_finger_velocities finger joint velocities * 0.04 s
    (Reach: 0:3 gripper_position, 3:5 fingers, 5:8 gripper velocity, 8:10 finger velocities)

``desired_goal`` is the target position (``target_position``), ``achieved_goal`` the gripper's
(Reach) or the object's position. The named layouts leave out the finger entries of the tasks
that lock the fingers (always 0 there). gymnasium-robotics' velocities are multiplied by the
control period, so they are displacements per step, not m/s (its docs' tables say m/s).

Conventions (Plappert et al. 2018): sparse reward ``-1`` until ``‖achieved - desired‖ < 0.05``,
``0`` on it; the episode never terminates and is truncated after 50 steps; an episode counts as
solved when the goal is met at its *last* step (``success_at = "final"``; evaluations also report
"ever succeeded"). Observations are float64 in the env and float32 in the TorchRL env (the
builder's cast). The table top is at z = 0.4 (the cube's centre rests at 0.425, the puck's at 0.42).

Importing this module registers the four tasks; gymnasium-robotics (and MuJoCo) is imported only
when an env is made.
"""
from __future__ import annotations

import contextlib
import functools
import io
import warnings

from ..layouts import ActionLayout, ObservationLayout
from ..tasks import GoalSpec, TaskSpec, register_task

FETCH_TASKS = ("FetchReach", "FetchPush", "FetchPickAndPlace", "FetchSlide")
#: the gymnasium-robotics version of each task's env id
FETCH_ENV_VERSION = "v4"
#: gymnasium-robotics' ``distance_threshold`` (all four tasks)
FETCH_DISTANCE_THRESHOLD = 0.05
#: physical value of a normalized 1.0: ``fetch_env.py`` multiplies the position action by 0.05
GRIPPER_STEP_M = 0.05
#: seconds per control step (``n_substeps`` 20 x MuJoCo timestep 0.002 s); the velocities are multiplied by it
CONTROL_DT = 0.04
#: z of the table top (the tables' top faces: 0.2 + 0.2 m) in the world frame of all four tasks
FETCH_TABLE_HEIGHT = 0.4
#: tasks whose fingers are locked closed (``block_gripper=True``)
FETCH_LOCKED_GRIPPER = ("FetchReach", "FetchPush", "FetchSlide")

_CONTROLLER_MODULES = {"FetchReach": "reach", "FetchPush": "push", "FetchPickAndPlace": "pick_and_place",
                       "FetchSlide": "slide"}

_GRIPPER = {"gripper_position": ("observation", 0, 3)}
_TARGET = {"target_position": ("desired_goal", 0, 3)}


def _object_layout(fingers: bool) -> ObservationLayout:
    fields = {
        **_GRIPPER,
        "object_position": ("observation", 3, 6),
        "object_relative_position": ("observation", 6, 9),
    }
    if fingers:
        fields["gripper_fingers"] = ("observation", 9, 11)
    fields.update({
        "object_orientation": ("observation", 11, 14),
        "object_relative_velocity": ("observation", 14, 17),
        "object_angular_velocity": ("observation", 17, 20),
        "gripper_velocity": ("observation", 20, 23),
    })
    if fingers:
        fields["gripper_finger_velocities"] = ("observation", 23, 25)
    return ObservationLayout({**fields, **_TARGET})


#: The named inputs of each task (finger entries only where the fingers move).
FETCH_OBSERVATION_LAYOUTS = {
    "FetchReach": ObservationLayout({**_GRIPPER, "gripper_velocity": ("observation", 5, 8), **_TARGET}),
    "FetchPush": _object_layout(fingers=False),
    "FetchPickAndPlace": _object_layout(fingers=True),
    "FetchSlide": _object_layout(fingers=False),
}

#: The 4-D action of every Fetch task: 0.05 m per axis, then the gripper command (+1 opens, -1
#: closes; ignored where the fingers are locked).
FETCH_ACTION_LAYOUT = ActionLayout([("gripper_displacement", 3, GRIPPER_STEP_M), ("gripper_command", 1, 1.0)])


@functools.lru_cache(maxsize=None)
def _import_gymnasium_robotics() -> None:
    """Import gymnasium-robotics (registers its envs) without its import-time console output
    (a farama-notifications message on stderr, deprecation warnings of other env families)."""
    with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()), \
            contextlib.redirect_stdout(io.StringIO()):
        warnings.simplefilter("ignore")
        import gymnasium
        import gymnasium_robotics

        gymnasium.register_envs(gymnasium_robotics)


def make_fetch_gym_env(task: str, *, seed=None, **kwargs):
    """The gymnasium env ``{task}-v4`` (``kwargs``: ``max_episode_steps``, ``render_mode``, ``reward_type``, ...).

    ``seed`` is not used here: the env is seeded at its first reset (gymnasium's envs then draw
    every later episode from that seeded generator).
    """
    import gymnasium

    if task not in FETCH_TASKS:
        raise ValueError(f"unknown Fetch task {task!r}; expected one of {FETCH_TASKS}")
    _import_gymnasium_robotics()
    kwargs = {k: v for k, v in kwargs.items() if v is not None}
    return gymnasium.make(f"{task}-{FETCH_ENV_VERSION}", **kwargs)


def _register() -> None:
    for name in FETCH_TASKS:
        module = _CONTROLLER_MODULES[name]
        register_task(TaskSpec(
            name=name,
            family="fetch",
            make_gym_env=functools.partial(make_fetch_gym_env, name),
            observation_layout=FETCH_OBSERVATION_LAYOUTS[name],
            action_layout=FETCH_ACTION_LAYOUT,
            success_key="is_success",
            success_at="final",
            terminates_on_success=False,
            goal=GoalSpec(threshold=FETCH_DISTANCE_THRESHOLD),
            controllers={
                "polished": f"torchrl_rlingua.controllers.fetch.{module}:controller",
                "draft": f"torchrl_rlingua.controllers.fetch.drafts.{module}:controller",
            },
            prompt_task=name,
            table_height=FETCH_TABLE_HEIGHT,
            description=f"gymnasium-robotics {name}-{FETCH_ENV_VERSION} (MuJoCo Fetch arm)",
        ))


_register()
