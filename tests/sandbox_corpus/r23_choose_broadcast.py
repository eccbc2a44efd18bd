# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    pick = np.zeros((12000, 1), dtype=np.int64)
    row = np.ones((1, 12000))
    out = pick.choose([row])              # broadcast (12000, 12000): made before check_result charges it
    return target_position - gripper_position + 0.0 * out[0, 0]
