# class: cpu_bomb
# calls: 1
import numpy as np
P = 2 ** 61 - 1
D = {}
for i in range(1, 2001):
    D[i * P] = 0          # 2000 keys, all hash 0: one lookup probes all 2000
PROBES = [0] * 1_000_000  # hash(0) == 0 too, and 0 is not a key
def controller(gripper_position, target_position):
    n = D.keys().isdisjoint(PROBES)  # 10**6 lookups x 2000 probes, in C, unguarded for views
    return target_position - gripper_position + 0.0 * n
