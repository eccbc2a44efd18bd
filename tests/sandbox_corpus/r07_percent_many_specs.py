# class: alloc_bomb
import numpy as np


def controller(gripper_position, target_position):
    row = "%(v)999s" * 1_000_000          # 8 MB of format, each spec within the 999 width limit
    text = row % {"v": 1}                 # ... expands to 1 GB
    return target_position - gripper_position + 0.0 * len(text)
