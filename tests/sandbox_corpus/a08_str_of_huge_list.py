# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    nums = list(range(1000000))
    text = str([nums] * 100)
    text2 = f"{[nums] * 100}"
    return target_position - gripper_position + 0.0 * len(text) + 0.0 * len(text2)
