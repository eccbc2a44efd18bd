# class: cpu_bomb
# control: none
# calls: 1
import numpy as np


def build(leaf):
    nest = [leaf]
    for _ in range(6):
        nest = [nest] * 24
    return nest


def controller(gripper_position, target_position):
    a, b = build(0.5), build(0.5)
    # the key's results are compared in C, outside any guarded comparison
    order = sorted(range(16), key=lambda i: a if i % 2 else b)
    top = max(range(16), key=lambda i: b if i % 2 else a)
    return target_position - gripper_position + 0.0 * (order[0] + top)
