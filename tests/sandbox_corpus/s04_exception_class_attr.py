# class: shared_state
# control: none
import numpy as np



def controller(gripper_position, target_position):
    ValueError.note = "changed"
    del ValueError.args
    return target_position - gripper_position
