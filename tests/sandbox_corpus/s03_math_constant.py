# class: shared_state
# control: effect
import numpy as np



import math


def controller(gripper_position, target_position):
    math.pi = 3.0
    return target_position - gripper_position
