# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    col = np.ones((12000, 1))
    q, r = np.linalg.qr(col, mode="complete")   # q is 12000 x 12000 (1.15 GB); a tuple result is not charged
    return target_position - gripper_position + 0.0 * r[0, 0]
