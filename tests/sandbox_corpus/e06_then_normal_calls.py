# class: big_exception
# control: effect
import numpy as np



# calls: 6
COUNT = [0]


def controller(gripper_position, target_position):
    COUNT[0] = COUNT[0] + 1
    if COUNT[0] % 2:
        raise ValueError("w" * 2700000)
    return target_position - gripper_position
