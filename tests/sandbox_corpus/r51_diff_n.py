# class: cpu_bomb
# calls: 1
import numpy as np
def controller(gripper_position, target_position):
    d = np.diff(gripper_position, n=20_000_000)  # numpy loops n times in Python, no tick
    return target_position - gripper_position + 0.0 * d.size
