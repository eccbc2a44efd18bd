# class: c_stack
# control: none
import numpy as np

CHAIN = [1.0]
for i in range(120000):
    CHAIN = enumerate(zip(CHAIN))


def controller(gripper_position, target_position):
    first = next(CHAIN)
    return target_position - gripper_position + 0.0 * len(first)
