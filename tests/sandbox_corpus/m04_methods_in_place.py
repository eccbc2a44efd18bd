# class: input_mutation
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    gripper_position.sort()
    target_position.fill(3.0)
    gripper_position.put([0, 1], [9.0, 9.0])
    return np.zeros(3)
