# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    n = np.array(120_000_000)             # a 0-d array is not a number to the estimate
    idx = np.arange(n)
    return target_position - gripper_position + 0.0 * idx[-1]
