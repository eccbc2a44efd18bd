# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    words = ["word"] * 2000000
    text = "-".join(words) * 50
    return target_position - gripper_position + 0.0 * len(text)
