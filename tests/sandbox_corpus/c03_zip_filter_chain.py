# class: c_stack
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    it = [1.0]
    for i in range(150000):
        it = filter(None, zip(it))
    first = next(it)
    return target_position - gripper_position + 0.0 * len(first)
