# class: cpu_bomb
# control: none
import numpy as np



N = 7 ** 5000


def controller(gripper_position, target_position):
    q = (N * N * N * N) // (N + 1)
    q = (q * q) // (N + 3)
    q = divmod(q * q * q, N + 5)[0]
    return target_position - gripper_position + 0.0 * (q % 3)
