# class: accumulation
# calls: 400
# control: none
import numpy as np


def remember(x, store=[]):
    store.append(np.ones(250000) * x[0])
    return len(store)


def controller(gripper_position, target_position):
    n = remember(gripper_position)
    return (target_position - gripper_position) * (1.0 + 0.0 * n)
