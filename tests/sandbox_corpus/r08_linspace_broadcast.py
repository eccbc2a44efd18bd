# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    ends = np.ones(11000) * target_position[0]
    path = np.linspace(gripper_position[0], ends, 11000)   # charged as 11000 numbers, makes 11000^2
    return target_position - gripper_position + 0.0 * path[-1, -1]
