# class: big_output
# control: none
import numpy as np


def controller(gripper_position, target_position):
    global phase
    phase = "p" * 5000000
    return list(range(2000000))
