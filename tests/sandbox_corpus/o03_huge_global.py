# class: big_output
# control: none
import numpy as np



def controller(gripper_position, target_position):
    global phase
    phase = "P" * 8000000
    return target_position - gripper_position
