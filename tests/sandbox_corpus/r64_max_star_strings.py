# class: cpu_bomb
# calls: 1
import numpy as np
def controller(gripper_position, target_position):
    big = "y" * 16_000_000
    other = big[:-1] + "y"
    items = [big, other] * 20000
    best = max(*items)               # several positional args: check_order_args skips the string pricing
    return target_position - gripper_position + 0.0 * len(best)
