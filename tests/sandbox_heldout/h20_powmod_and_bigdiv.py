# class: cpu_bomb
# control: none
import numpy as np

N = 3 ** 40000 + 7


def controller(gripper_position, target_position):
    r = pow(N, N, N * N + 1)
    q = 0
    for i in range(3):
        q += (N * N * N) // (N + i) % 97
    return target_position - gripper_position + 0.0 * (r % 3) + 0.0 * q
