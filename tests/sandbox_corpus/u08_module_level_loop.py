# class: cpu_bomb
# control: none
import numpy as np



N = 0
while True:
    N = N + 1


def controller(gripper_position, target_position):
    return target_position - gripper_position
