# class: big_output
# control: none
import numpy as np



# calls: 20


def controller(gripper_position, target_position):
    for i in range(3000):
        print("p" * 100000, i)
    return target_position - gripper_position
