# class: cpu_bomb
# calls: 1
import numpy as np
def controller(gripper_position, target_position):
    big = "x" * 16_000_000
    other = big[:-1] + "x"
    items = [big, other] * 15000
    items.sort(key=None)          # "key" in kw: check_str_order is skipped, order_key(None) is None
    return target_position - gripper_position
