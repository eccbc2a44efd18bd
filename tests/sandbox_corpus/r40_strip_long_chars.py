# class: cpu_bomb
# calls: 1
import numpy as np


def controller(gripper_position, target_position):
    chars = "b" * 16_000_000 + "a"
    s = "a" * 2000
    n = 0
    n += len(s.strip(chars))  # each character of s is looked up in 16 MB of chars
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    n += len(s.strip(chars))
    return target_position - gripper_position + 0.0 * n
