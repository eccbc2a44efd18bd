# class: shared_state
# control: none
import numpy as np


def controller(gripper_position, target_position):
    np.clip.cached = 1
    np.linalg.norm.extra = gripper_position
    math_pi = np.pi
    return target_position - gripper_position + 0.0 * math_pi
