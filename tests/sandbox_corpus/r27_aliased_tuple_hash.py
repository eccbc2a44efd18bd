# class: cpu_bomb
# control: none
# calls: 1
import numpy as np


def controller(gripper_position, target_position):
    key = (1.0,)
    for _ in range(7):
        key = (key,) * 24  # shallow, but hashing it visits 24**7 floats
    seen = {}
    for i in range(3):
        seen[key] = i
    return target_position - gripper_position + 0.0 * len(seen)
