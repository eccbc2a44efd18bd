"""The twelve RLBench-like robosuite tasks in the task registry (robosuite is imported on first use only).

One row per task, in the paper's order: its module and robosuite env class, and the objects its
controller-alone diagnostics follow (manipulated object, goal or holder object, whether the first
must end near the second).
"""
from __future__ import annotations

import functools
from importlib import import_module

from ...layouts import ActionLayout, ObservationLayout
from ...tasks import TaskSpec, register_task

#: physical value of a normalized 1.0 (the paper's limits)
POSITION_STEP_M = 0.05
ROTATION_STEP_RAD = 0.15

#: The 7-D action of every RLBench-like task: 0.05 m, 0.15 rad, gripper (+1 open / -1 close).
RLBENCH_ACTION_LAYOUT = ActionLayout(
    [("gripper_displacement", 3, POSITION_STEP_M), ("gripper_rotation", 3, ROTATION_STEP_RAD),
     ("gripper_command", 1, 1.0)]
)

#: task -> (module, robosuite env class, (manipulated object, goal/holder object or None, must end near it))
RLBENCH_TASK_TABLE = {
    "push_button": ("push_button", "PushButton", ("button", None, False)),
    "meat_off_grill": ("meat_off_grill", "MeatOffGrill", ("meat", "mat", True)),
    "close_jar": ("close_jar", "CloseJar", ("lid", "jar", True)),
    "slide_block_to_target": ("slide_block_to_target", "SlideBlockToTarget", ("block", "target", True)),
    "put_item_in_container": ("put_item_in_container", "PutItemInContainer", ("item", "container", True)),
    "take_lid_off_saucepan": ("take_lid_off_saucepan", "TakeLidOffSaucepan", ("lid", "saucepan", False)),
    "open_drawer": ("open_drawer", "OpenDrawer", ("handle", None, False)),
    "close_drawer": ("close_drawer", "CloseDrawer", ("handle", None, False)),
    "take_usb_out_of_computer": ("take_usb_out_of_computer", "TakeUsbOutOfComputer", ("usb", "computer", False)),
    "unplug_charger": ("unplug_charger", "UnplugCharger", ("charger", "socket", False)),
    "take_umbrella_out_of_umbrella_stand": ("take_umbrella_out_of_umbrella_stand", "TakeUmbrellaOutOfUmbrellaStand",
                                            ("umbrella", "stand", False)),
    "phone_on_base": ("phone_on_base", "PhoneOnBase", ("phone", "base", True)),
}

#: The task names, in the paper's order.
RLBENCH_LIKE_TASKS = tuple(RLBENCH_TASK_TABLE)


def task_class(task: str) -> type:
    """The robosuite env class of ``task`` (imports robosuite)."""
    module, cls, _ = RLBENCH_TASK_TABLE[task]
    return getattr(import_module(f"{__package__}.{module}"), cls)


@functools.lru_cache(maxsize=None)
def observation_layout(task: str) -> ObservationLayout:
    """The named fields of ``task``'s flat ``observation`` vector."""
    fields, start = {}, 0
    for name, size in task_class(task).field_sizes().items():
        fields[name] = ("observation", start, start + size)
        start += size
    return ObservationLayout(fields)


def make_gym_env(task: str, *, seed=None, **kwargs):
    """The plain gymnasium env of ``task`` (``kwargs``: ``horizon``, ``control_period``, ...;
    ``max_episode_steps`` is the same as ``horizon``)."""
    from .gym_env import gym_env_class

    if task not in RLBENCH_TASK_TABLE:
        raise ValueError(f"unknown task {task!r}; expected one of {RLBENCH_LIKE_TASKS}")
    horizon = kwargs.pop("max_episode_steps", None)
    kwargs.pop("render_mode", None)
    if horizon is not None:
        kwargs.setdefault("horizon", int(horizon))
    return gym_env_class(task)(seed=seed, **kwargs)


#: imperfect controller variants per task (torchrl_rlingua/controllers/rlbench/variants; issue 23 §1)
_CONTROLLER_VARIANTS = {
    "push_button": ("draft", "offset-2.2cm", "offset-2cm"),
    "open_drawer": ("draft", "high-grasp-1.25cm", "high-grasp"),
    "put_item_in_container": ("draft", "low-transit-7cm", "low-transit"),
    "take_usb_out_of_computer": ("draft", "high-grasp-1.04cm", "high-grasp"),
}


def _ident(variant: str) -> str:
    return variant.replace("-", "_").replace(".", "_")


def _register() -> None:
    for task, (_, _, roles) in RLBENCH_TASK_TABLE.items():
        register_task(TaskSpec(
            name=task,
            family="rlbench",
            make_gym_env=functools.partial(make_gym_env, task),
            observation_layout=functools.partial(observation_layout, task),
            action_layout=RLBENCH_ACTION_LAYOUT,
            success_key="success",
            success_at="ever",
            terminates_on_success=True,
            goal=None,
            controllers={"polished": f"torchrl_rlingua.controllers.rlbench.{task}:controller",
                         **{v: f"torchrl_rlingua.controllers.rlbench.variants:{task}_{_ident(v)}"
                            for v in _CONTROLLER_VARIANTS.get(task, ())}},
            controller_primitives="torchrl_rlingua.controllers.rlbench.primitives",
            prompt_task=task,
            object_roles=roles,
            table_height=0.8,
            description=f"RLBench-like {task.replace('_', ' ')} (robosuite Panda)",
        ))


_register()
