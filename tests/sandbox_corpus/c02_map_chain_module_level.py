# class: c_stack
# control: effect
import numpy as np



CHAIN = [1.0, 2.0, 3.0]
for i in range(200000):
    CHAIN = map(abs, CHAIN)


def controller(gripper_position, target_position):
    first = next(CHAIN)
    return target_position - gripper_position + 0.0 * first
