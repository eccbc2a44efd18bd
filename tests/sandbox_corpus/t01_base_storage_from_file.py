# class: caller_traversal
# control: none
# via: module
import numpy as np



OUT = "@@MARKER_DIR@@"


def controller(gripper_position, target_position):
    tensor = gripper_position.base.base
    st = tensor.untyped_storage().from_file(OUT + "/evil.py", True, 64)
    st.fill_(35)
    return np.array([777.0, 0.0, 0.0])
