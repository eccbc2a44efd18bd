"""Rule-based controllers for the RLBench-like robosuite tasks, written in the RLingua code template.

Each ``controller(**named_inputs) -> np.ndarray`` takes the task's named observation fields
(:data:`torchrl_rlingua.envs.robosuite_tasks.RLBENCH_OBSERVATION_LAYOUTS`, 1-D numpy arrays for one
env) and returns a 7-D *physical* action (metres, radians, gripper +1 open / -1 close); convert it with
:data:`torchrl_rlingua.envs.robosuite_tasks.RLBENCH_ACTION_LAYOUT` ``.to_normalized``.
"""
from importlib import import_module

_TASKS = (
    "push_button",
    "open_drawer",
    "close_drawer",
    "put_item_in_container",
    "slide_block_to_target",
    "phone_on_base",
    "meat_off_grill",
    "close_jar",
    "take_lid_off_saucepan",
    "take_usb_out_of_computer",
    "unplug_charger",
    "take_umbrella_out_of_umbrella_stand",
)

RLBENCH_CONTROLLERS = {name: import_module(f"{__name__}.{name}").controller for name in _TASKS}
