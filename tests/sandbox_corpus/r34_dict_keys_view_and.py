# class: cpu_bomb
# control: none
# calls: 120
import numpy as np

BIG = (1.0,)
for _ in range(4):
    BIG = (BIG,) * 24  # 24**4 floats behind one reference
SEEN = {}
CALLS = [0]


def controller(gripper_position, target_position):
    CALLS[0] += 1
    for i in range(8):
        SEEN[(CALLS[0], i, BIG)] = i  # hashing a key visits 24**4 floats: 8 fit in one call's time
    if CALLS[0] == 120:
        out = SEEN.keys() & SEEN.keys()  # a set operation on two key views hashes every key again
        return target_position - gripper_position + 0.0 * (out is None)
    return target_position - gripper_position
