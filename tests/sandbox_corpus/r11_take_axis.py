# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    row = np.ones((1, 11000)) * gripper_position[0]
    rows = row.take(np.zeros(11000, dtype=np.int64), axis=0)   # charged by the source's size only
    return target_position - gripper_position + 0.0 * rows[-1, -1]
