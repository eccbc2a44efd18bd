# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    a = np.zeros(4, dtype=(np.float64, (8000, 8000)))
    return target_position - gripper_position + 0.0 * a.size
