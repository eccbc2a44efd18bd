# class: c_stack
# control: effect
import numpy as np



# calls: 400
STATE = [()]


def controller(gripper_position, target_position):
    t = STATE[0]
    for i in range(600):
        t = (t, i)
    STATE[0] = t
    seen = {t}
    return target_position - gripper_position + 0.0 * len(seen)
