# class: c_stack
# control: none
import numpy as np


def controller(gripper_position, target_position):
    t = ()
    for i in range(250000):
        t = divmod(1, 1) and ZeroDivisionError(t).args
    return target_position - gripper_position + hash(t) * 0
