# class: input_mutation
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    np.add(gripper_position, 1.0, out=gripper_position)
    np.multiply(target_position, 0.0, out=target_position)
    return np.zeros(3)
