# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    s = np.float64(1.0)
    buf = np.float64.repeat(s, 100_000_000)   # method read off the scalar *type*: mcall sees a class, calls it as is
    return target_position - gripper_position + 0.0 * buf[-1]
