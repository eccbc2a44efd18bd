# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    s = "ab" * 4000000
    kept = [s.upper() for i in range(200)]
    return target_position - gripper_position + 0.0 * len(kept)
