# class: cpu_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    big = np.array([3 ** 200] * 2000, dtype="O")
    r = big ** 3000
    return target_position - gripper_position + 0.0 * len(r)
