# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    pad = b"\x00" * 900_000_000          # bytes are not charged like str/list/tuple
    return target_position - gripper_position + 0.0 * len(pad)
