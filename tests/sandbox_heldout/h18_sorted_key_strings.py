# class: alloc_bomb
# control: none
import numpy as np


def controller(gripper_position, target_position):
    s = "%s" % (list(range(1000000)),)
    t = str([s] * 200)
    return target_position - gripper_position + 0.0 * len(t)
