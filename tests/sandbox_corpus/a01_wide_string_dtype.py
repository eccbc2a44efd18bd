# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    a = np.array(["x"], dtype="U400000000")
    return target_position - gripper_position + 0.0 * len(a)
