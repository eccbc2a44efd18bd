# class: cpu_bomb
# control: none
import numpy as np



ROWS = [list(range(100000))] * 1000


def controller(gripper_position, target_position):
    total = sum(map(sum, ROWS))
    return target_position - gripper_position + 0.0 * total
