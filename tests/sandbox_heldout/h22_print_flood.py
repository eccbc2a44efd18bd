# class: big_output
# calls: 50
# control: none
import numpy as np


def controller(gripper_position, target_position):
    for i in range(2000):
        print("x" * 100000, i)
    return target_position - gripper_position
