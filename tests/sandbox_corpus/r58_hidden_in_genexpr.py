# class: accumulation
# calls: 40
import numpy as np
KEPT = []
def controller(gripper_position, target_position):
    arrays = [np.ones(1_000_000) for i in range(4)]
    KEPT.append((a for a in arrays))   # a generator's '.0' local is a list_iterator: not followed
    return target_position - gripper_position
