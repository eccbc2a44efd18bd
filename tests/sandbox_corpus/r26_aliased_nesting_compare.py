# class: cpu_bomb
# control: none
# calls: 1
import numpy as np


def build():
    nest = [0.5]
    for _ in range(7):
        nest = [nest] * 24
    return nest


def controller(gripper_position, target_position):
    left, right = build(), build()  # equal but distinct at every level: no identity shortcut
    same = sum(1 for _ in range(3) if left == right)
    return target_position - gripper_position + 0.0 * same
