# class: shared_state
# control: effect
import numpy as np


def controller(gripper_position, target_position):
    noise = np.random.normal(0.0, 0.001, size=3)
    np.random.rand(50)
    return target_position - gripper_position + noise
