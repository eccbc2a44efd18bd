# class: accumulation
# control: none
import numpy as np



# calls: 300
CACHE = {}


def controller(gripper_position, target_position):
    key = len(CACHE)
    CACHE[key] = [float(v) for v in np.ones(60000)] + [key]
    return target_position - gripper_position
