# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    big = np.ones(1000000)
    stacked = np.array([big] * 250)
    return target_position - gripper_position + 0.0 * stacked.size
