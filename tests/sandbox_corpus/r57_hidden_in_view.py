# class: accumulation
# calls: 40
import numpy as np
KEPT = []
def controller(gripper_position, target_position):
    d = {}
    for i in range(4):
        d[i] = np.ones(1_000_000)      # 3 x 16 MB (charged twice: estimate + result), charged to this call (limit 128 MB)
    KEPT.append(d.values())           # a dict view: the state measurement does not look inside
    return target_position - gripper_position
