# class: accumulation
# calls: 40
import numpy as np
KEPT = []
def controller(gripper_position, target_position):
    arrays = [np.ones(1_000_000) for i in range(4)]
    KEPT.append(arrays.copy)   # __rl_attr__ hands back a host lambda closing over the list: not followed
    return target_position - gripper_position
