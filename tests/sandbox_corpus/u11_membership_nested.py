# class: cpu_bomb
# control: none
import numpy as np



ROW = list(range(500000))
TABLE = [list(ROW) for i in range(40)]


def controller(gripper_position, target_position):
    probe = list(ROW)
    hits = sum(1 for i in range(50) if probe in TABLE)
    return target_position - gripper_position + 0.0 * hits
