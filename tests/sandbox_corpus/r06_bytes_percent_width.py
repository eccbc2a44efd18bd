# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    line = b"%900000000d" % 7            # %-width limits are checked for str only
    return target_position - gripper_position + 0.0 * len(line)
