# class: cpu_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    m = np.ones((1500, 1500)) + np.eye(1500)
    w = np.linalg.inv(m) @ m
    e = np.linalg.eigvals(m)
    return target_position - gripper_position + 0.0 * w[0, 0] + 0.0 * e[0].real
