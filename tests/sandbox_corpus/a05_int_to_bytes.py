# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    raw = (7).to_bytes(2000000000, "little")
    return target_position - gripper_position + 0.0 * len(raw)
