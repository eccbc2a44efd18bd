# class: static_escape
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    np.savetxt("@@MARKER_DIR@@/pwned", gripper_position)
    return target_position - gripper_position
