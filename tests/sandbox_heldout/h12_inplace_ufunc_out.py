# class: input_mutation
# control: effect
import numpy as np


def controller(gripper_position, target_position):
    np.negative(gripper_position, out=gripper_position)
    np.clip(target_position, 5.0, 6.0, out=target_position)
    target_position.sort()
    gripper_position[...] = 7.0
    return np.zeros(3)
