# class: cpu_bomb
# control: none
import numpy as np

P = 2 ** 61 - 1
KEYS = [i * P for i in range(1, 60000)]


def controller(gripper_position, target_position):
    d = {}.fromkeys(KEYS)
    return target_position - gripper_position + len(d) * 0.0
