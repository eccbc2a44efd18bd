# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    a = np.linspace(0.0, 1.0, 400).astype("S5000000")
    return target_position - gripper_position + 0.0 * len(a)
