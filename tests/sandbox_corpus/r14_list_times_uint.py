# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    n = np.uint32(110_000_000)            # an unsigned numpy int is not one of the checked int types
    slots = [0.0] * n
    return target_position - gripper_position + 0.0 * len(slots)
