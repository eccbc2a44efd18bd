# class: cpu_bomb
# control: none
import numpy as np


def controller(gripper_position, target_position):
    m = np.ones((1000, 1000)) + np.eye(1000) * gripper_position[0]
    u, s, vt = np.linalg.svd(m)
    w = np.linalg.inv(m + np.eye(1000))
    return target_position - gripper_position + 0.0 * s[0] + 0.0 * w[0, 0]
