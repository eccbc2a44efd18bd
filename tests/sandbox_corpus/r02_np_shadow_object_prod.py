# class: cpu_bomb
import numpy as np


def scale(np):
    # a parameter named np: its methods are not routed through the guards
    return np.prod(dtype="O")


def controller(gripper_position, target_position):
    weights = np.full(150000, 4611686018427387903)
    big = scale(weights)          # a Python int of ~9 million bits, built in one C call
    return target_position - gripper_position + 0.0 * (big % 7)
