# class: cpu_bomb
# control: none
# calls: 1
import numpy as np

DIGITS = "f" * 1_000_000


def controller(gripper_position, target_position):
    n = int(DIGITS, 16)  # 4 million bits, in linear time
    q = n // (n >> 2_000_000)  # schoolbook division: quadratic
    r = divmod(n, (n >> 1_900_000) + 1)[1]
    return target_position - gripper_position + 0.0 * (q % 3 + r % 5)
