# class: cpu_bomb
# control: none
# calls: 1
import numpy as np

PROBE = "x" * 4_000_000
NEAR = "x" * 3_999_999 + "y"
HAY = [NEAR] * 200000


def controller(gripper_position, target_position):
    # each comparison is a full-length memcmp: 200 000 of 4 MB per test
    hits = sum(1 for _ in range(5) if PROBE in HAY)
    return target_position - gripper_position + 0.0 * hits
