# class: c_stack
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    t = ()
    for i in range(200000):
        t = (t,)
    seen = {t: 1}
    return target_position - gripper_position + 0.0 * len(seen)
