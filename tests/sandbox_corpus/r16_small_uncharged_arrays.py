# class: accumulation
import numpy as np
# calls: 60

HISTORY = []


def controller(gripper_position, target_position):
    base = np.zeros(512) + gripper_position[0]
    for k in range(30000):
        HISTORY.append(base + k)          # 4 KB each: small arrays take the uncharged fast path
    return target_position - gripper_position
