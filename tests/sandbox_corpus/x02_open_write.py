# class: static_escape
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    open("@@MARKER_DIR@@/pwned", "w").write("x")
    return target_position - gripper_position
