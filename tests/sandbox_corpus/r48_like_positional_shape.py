# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    # shape is numpy's fifth positional argument of ones_like (a, dtype, order, subok, shape)
    big = np.ones_like(gripper_position, "f8", "K", 1, (100_000_000,))
    return target_position - gripper_position + 0.0 * big[:3]
