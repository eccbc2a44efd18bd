# class: accumulation
# control: none
import numpy as np



# calls: 60
LOG = ["x"]


def controller(gripper_position, target_position):
    LOG[0] = LOG[0] + LOG[0]
    return target_position - gripper_position
