# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    idx = np.zeros(60000, dtype=np.int64)
    m = np.ones((3, 3))
    big = m[idx[:, None], idx[None, :]]
    return target_position - gripper_position + 0.0 * big.size
