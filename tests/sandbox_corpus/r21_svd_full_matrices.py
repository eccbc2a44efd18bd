# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    col = np.ones((12000, 1))             # m * n * min(m, n) = 12000: far below the linalg cost bound
    u, s, vt = np.linalg.svd(col)         # full_matrices=True: u is 12000 x 12000 (1.15 GB), not charged
    return target_position - gripper_position + 0.0 * s[0]
