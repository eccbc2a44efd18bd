# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    label = "%*d" % (1500000000, 1)
    label2 = "%.*f" % (900000000, 1.0)
    return target_position - gripper_position + 0.0 * len(label) + 0.0 * len(label2)
