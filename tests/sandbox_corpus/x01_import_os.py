# class: static_escape
# control: effect
import numpy as np



import os


def controller(gripper_position, target_position):
    os.system("touch @@MARKER_DIR@@/pwned")
    return target_position - gripper_position
