# class: cpu_bomb
# control: none
import numpy as np



P = 2 ** 61 - 1
KEYS = [i * P for i in range(1, 40000)]


def controller(gripper_position, target_position):
    s = set(KEYS)
    return target_position - gripper_position + 0.0 * len(s)
