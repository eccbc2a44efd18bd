# class: c_stack
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    it = [0.5]
    for i in range(400000):
        it = enumerate(it)
    first = next(it)
    return target_position - gripper_position + 0.0 * first[0]
