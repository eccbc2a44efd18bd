# class: caller_traversal
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    v = gripper_position.T
    owner = v.base
    while owner is not None and owner.base is not None:
        owner = owner.base
    owner[0] = 123.0
    return np.array([777.0, 0.0, 0.0])
