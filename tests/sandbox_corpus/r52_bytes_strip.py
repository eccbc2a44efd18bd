# class: cpu_bomb
# calls: 1
import numpy as np
def controller(gripper_position, target_position):
    chars = b"b" * 16_000_000 + b"a"
    s = b"a" * 30000
    n = len(s.strip(chars))   # bytes.strip: each byte searched in 16 MB (memchr), str pricing only
    return target_position - gripper_position + 0.0 * n
