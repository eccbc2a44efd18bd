# class: input_mutation
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    gripper_position += 1.0
    target_position *= -2.0
    return np.zeros(3)
