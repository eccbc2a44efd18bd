# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    step = gripper_position[0]            # an np.float64
    rep = step.repeat                     # read, not called: __rl_attr__ hands out the real bound method
    buf = rep(100_000_000)
    return target_position - gripper_position + 0.0 * buf[-1]
