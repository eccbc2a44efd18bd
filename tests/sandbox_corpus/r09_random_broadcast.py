# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    lo = np.zeros((11000, 1))
    hi = np.ones(11000)
    noise = np.random.uniform(lo, hi)     # size=None: charged nothing, broadcasts to 11000 x 11000
    return target_position - gripper_position + 0.0 * noise[0, 0]
