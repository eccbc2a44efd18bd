# class: cpu_bomb
# calls: 1
import numpy as np
P = 2 ** 61 - 1
D = {}
for i in range(1, 3001):
    D[i * P] = i          # 3000 keys, all hash 0
LAST = 3000 * P           # a distinct int object equal to the last key
def controller(gripper_position, target_position):
    probes = [LAST] * 200_000          # max_sort_items
    s = sorted(probes, key=D.get)      # each key call walks 3000 colliding entries in C; checked_key never reads the clock
    return target_position - gripper_position + 0.0 * len(s)
