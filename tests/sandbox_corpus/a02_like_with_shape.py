# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    a = np.zeros_like(gripper_position, shape=(15000, 15000))
    b = np.ones_like(target_position, shape=(20000, 20000), dtype=np.float64)
    return target_position - gripper_position + 0.0 * a.size + 0.0 * b.size
