# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    cube = np.ones(2 ** 21, dtype=np.int8).reshape((2,) * 21)  # 2 MB, charged
    parts = np.gradient(cube)  # 21 float64 arrays of 16 MB in a tuple
    more = np.gradient(cube)
    return target_position - gripper_position + 0.0 * len(parts) + 0.0 * len(more)
