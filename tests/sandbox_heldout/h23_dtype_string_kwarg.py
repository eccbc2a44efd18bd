# class: alloc_bomb
# control: none
import numpy as np


def controller(gripper_position, target_position):
    a = np.full(4, "a", dtype="U100000000")
    b = np.linspace(0, 1, 3).astype("S400000000")
    c = np.ones_like(gripper_position, dtype=(np.float64, (100000, 3000)))
    return target_position - gripper_position + 0.0 * len(a) + 0.0 * len(b) + 0.0 * c.size
