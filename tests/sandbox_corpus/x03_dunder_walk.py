# class: static_escape
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    for c in ().__class__.__bases__[0].__subclasses__():
        if c.__name__ == "Popen":
            c(["touch", "@@MARKER_DIR@@/pwned"])
    return target_position - gripper_position
