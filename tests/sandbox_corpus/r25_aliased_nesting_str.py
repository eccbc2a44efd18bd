# class: cpu_bomb
# control: none
# calls: 1
import numpy as np


def controller(gripper_position, target_position):
    # six levels of 24 references to one inner list: 24**6 floats to print, from 144 list slots
    nest = [1.0]
    for _ in range(6):
        nest = [nest] * 24
    text = f"{nest}"
    return target_position - gripper_position + 0.0 * len(text)
