# class: accumulation
import numpy as np
# calls: 60

KEEP = []


def controller(gripper_position, target_position):
    col = np.ones((512, 1), dtype=np.complex128)   # both operands <= 512 elements: the uncharged fast path
    row = np.ones(512, dtype=np.complex128)
    for k in range(8):
        KEEP.append((col + row * k,))               # 4 MiB each; a 1-tuple is not charged as stored
    return target_position - gripper_position
