# class: cpu_bomb
# calls: 1
import numpy as np


def controller(gripper_position, target_position):
    big = "x" * 16_000_000
    other = big[:-1] + "x"           # equal to big, another object: no identity shortcut
    items = [big, other] * 15000     # 30 000 references, 240 kB
    items.sort()                     # each comparison is a 16 MB memcmp, all of them in C
    return target_position - gripper_position
