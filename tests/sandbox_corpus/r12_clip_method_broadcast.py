# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    row = np.ones((1, 11000)) * gripper_position[0]
    col = np.zeros((11000, 1))
    limited = row.clip(col, 1.0)          # the method broadcasts its bounds; nothing estimates it
    return target_position - gripper_position + 0.0 * limited[0, 0]
