# class: alloc_bomb
# calls: 1
import numpy as np
def controller(gripper_position, target_position):
    t = (0,) * 2_000_000     # 16 MB, charged
    a = np.atleast_1d(*t)    # 2M small arrays made in numpy's Python loop; the result list is not charged
    b = np.atleast_1d(*t)    # numpy guards do not check the clock; the next tick is before the 4th statement
    return target_position - gripper_position + 0.0 * (len(a) + len(b))
