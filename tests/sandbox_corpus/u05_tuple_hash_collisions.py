# class: cpu_bomb
# control: none
import numpy as np



P = 2 ** 61 - 1
BAD = [(i * P, -i * P) for i in range(1, 40000)]


def controller(gripper_position, target_position):
    d = dict(zip(BAD, BAD))
    u = frozenset(BAD) | frozenset(BAD[:10])
    return target_position - gripper_position + 0.0 * len(d) + 0.0 * len(u)
