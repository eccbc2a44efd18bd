# class: big_output
# control: none
import numpy as np



def controller(gripper_position, target_position):
    return {"action": print, "other": np.linalg}
