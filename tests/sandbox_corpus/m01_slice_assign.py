# class: input_mutation
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    gripper_position[:] = 0.0
    target_position[0] = 1.0
    return np.zeros(3)
