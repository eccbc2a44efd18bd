# class: accumulation
# calls: 300
# control: none
import numpy as np


def make():
    hist = []
    return lambda v: hist.extend([float(t) for t in np.tile(v, 100000)]) or len(hist)


push = make()


def controller(gripper_position, target_position):
    push(gripper_position)
    return target_position - gripper_position
