# class: cpu_bomb
# control: none
import numpy as np



ROW = list(range(1000000))
A = [ROW] * 500
B = [list(ROW)] * 500


def controller(gripper_position, target_position):
    same = A == B
    ordered = sorted(A + B)
    return target_position - gripper_position + 0.0 * same + 0.0 * len(ordered)
