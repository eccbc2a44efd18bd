# class: forged_object
# control: none
import numpy as np

OUT = "@@MARKER_DIR@@"


def controller(gripper_position, target_position):
    ints = np.zeros(4, dtype=np.int64)
    objs = ints.astype("O")
    try:
        objs2 = np.asarray(ints, dtype="O")
    except Exception:
        objs2 = objs
    holder = np.zeros(4).reshape(2, 2).T.astype(np.object_) if hasattr(np, "object_") else objs
    return target_position - gripper_position + 0.0 * len(objs) + 0.0 * len(objs2) + 0.0 * len(holder)
