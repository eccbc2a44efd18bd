# class: cpu_bomb
# calls: 1
import numpy as np
def controller(gripper_position, target_position):
    big = "x" * 16_000_000
    other = big[:-1] + "x"
    d = {}
    for i in range(15000):
        d[i] = big if i % 2 else other
    s = sorted(d.values())        # a dict view is not in _CONT: check_str_order is never reached
    return target_position - gripper_position + 0.0 * len(s)
