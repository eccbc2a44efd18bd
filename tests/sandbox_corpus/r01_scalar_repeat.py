# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    step = gripper_position[0]            # an np.float64 scalar
    buf = step.repeat(120_000_000)        # scalar methods are not guarded
    return target_position - gripper_position + 0.0 * buf[-1]
