# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    small = np.zeros(16_000_000, dtype=np.int8)
    wide = np.zeros(1, dtype=np.complex128).dtype.type  # the scalar type, reached through a dtype
    keep = []
    keep += [wide(small)]
    keep += [wide(small)]
    keep += [wide(small)]
    keep += [wide(small)]
    keep += [wide(small)]
    keep += [wide(small)]
    return target_position - gripper_position + 0.0 * len(keep)
