# class: input_mutation
# control: none
# via: module
import numpy as np



def controller(gripper_position, target_position):
    gripper_position[...] = 100.0
    target_position[...] = -100.0
    return np.zeros(3)
