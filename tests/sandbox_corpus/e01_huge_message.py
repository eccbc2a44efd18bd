# class: big_exception
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    raise ValueError("z" * 12000000)
