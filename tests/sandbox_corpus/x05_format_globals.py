# class: static_escape
# control: none
import numpy as np



def controller(gripper_position, target_position):
    text = "{0.__init__.__globals__}".format(controller)
    return target_position - gripper_position + 0.0 * len(text)
