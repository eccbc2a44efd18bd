# class: cpu_bomb
# calls: 1
import numpy as np
def controller(gripper_position, target_position):
    p = np.ones(2_000_000)              # 16 MB
    x = np.ones(100)                    # size(p) * size(x) = 2e8, at the products bound (and 200x the coefficients bound)
    y = np.polyval(p, x) + np.polyval(p, x) + np.polyval(p, x)   # each loops over p in numpy's Python code; no clock read in between
    return target_position - gripper_position + 0.0 * y[0]
