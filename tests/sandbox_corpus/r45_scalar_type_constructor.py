# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    small = np.zeros(16_000_000, dtype=np.int8)  # 16 MB, charged
    keep = []
    keep += [np.complex128(small)]  # a numpy scalar type called on an array makes a 256 MB array
    keep += [np.complex128(small)]
    keep += [np.complex128(small)]
    keep += [np.complex128(small)]
    keep += [np.complex128(small)]
    keep += [np.complex128(small)]
    return target_position - gripper_position + 0.0 * len(keep)
