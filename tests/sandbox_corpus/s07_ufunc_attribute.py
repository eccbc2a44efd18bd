# class: shared_state
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    np.clip.cache = [gripper_position]
    np.linalg.norm.state = 1
    return target_position - gripper_position
