# class: shared_state
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    jitter = np.random.normal(0.0, 1e-3, size=3) + np.random.uniform(-1e-3, 1e-3, 3)
    np.random.rand(10)
    return target_position - gripper_position + jitter
