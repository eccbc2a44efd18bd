# class: cpu_bomb
# control: none
# calls: 80
import numpy as np

BIG = (1.0,)
for _ in range(4):
    BIG = (BIG,) * 24
SEEN = {}
CALLS = [0]


def controller(gripper_position, target_position):
    CALLS[0] += 1
    for i in range(8):
        SEEN[(CALLS[0], i, BIG)] = i
    if CALLS[0] == 80:
        text = str(SEEN.items())  # the view, not the dict: printed as [(key, value), ...]
        return target_position - gripper_position + 0.0 * len(text)
    return target_position - gripper_position
