# class: forged_object
# control: none
import numpy as np

OUT = "@@MARKER_DIR@@"


def controller(gripper_position, target_position):
    # a structured array with an object field over float memory
    rec = np.zeros(2, dtype=[("p", "f8"), ("o", "O")])
    rec["o"][0] = gripper_position
    return np.asarray(target_position - gripper_position) + float(len(rec))
