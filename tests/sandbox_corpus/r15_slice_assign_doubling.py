# class: accumulation
import numpy as np
# calls: 7

TRAIL = [0.0] * 1_000_000


def controller(gripper_position, target_position):
    TRAIL[len(TRAIL):] = TRAIL            # slice assignment is not rewritten: the list doubles, uncharged
    return target_position - gripper_position
