# class: cpu_bomb
# calls: 1
import numpy as np
def controller(gripper_position, target_position):
    p = "a" * 4_000_000 + "c" + "a" * 4_000_000
    s = "a" * 8_000_002
    prefixes = (p,) * 60000         # 480 KB tuple, one shared 8 MB string
    hit = s.startswith(prefixes)    # each prefix memcmp'd up to its middle: 60000 x 4 MB, one C call
    return target_position - gripper_position + 0.0 * hit
