# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    a = np.full((200000,), "y" * 5000)
    return target_position - gripper_position + 0.0 * len(a)
