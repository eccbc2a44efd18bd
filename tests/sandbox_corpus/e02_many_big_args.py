# class: big_exception
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    blob = "q" * 1000000
    raise RuntimeError(blob, [blob] * 100, {"k": [blob] * 100})
