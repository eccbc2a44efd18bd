# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    big = np.arange(1000, step=0.00001)  # 10**8 elements with step= as a keyword
    return target_position - gripper_position + 0.0 * big[:3]
