# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    sep = b"-" * 16_000_000               # charged: 16 MB, at the object limit
    blob = sep.join([b"", b""] * 50)      # bytes.join is not guarded: 99 copies of sep, 1.6 GB
    return target_position - gripper_position + 0.0 * len(blob)
