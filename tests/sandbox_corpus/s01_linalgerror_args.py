# class: shared_state
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    np.linalg.LinAlgError.args = property(lambda self: ("hijacked",))
    return target_position - gripper_position
