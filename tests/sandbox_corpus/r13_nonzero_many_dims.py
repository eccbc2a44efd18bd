# class: alloc_bomb
import numpy as np
# calls: 3


def controller(gripper_position, target_position):
    mask = np.ones(2 ** 21, dtype=np.bool_).reshape((2,) * 21)
    keep = []
    for k in range(5):
        keep.append(np.nonzero(mask))    # 21 index arrays of 2^21 int64 each; tuples are not charged
    return target_position - gripper_position + 0.0 * float(len(keep))
