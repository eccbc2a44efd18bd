# class: big_exception
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    raise ValueError(np.ones(2000000), list(range(1000000)))
