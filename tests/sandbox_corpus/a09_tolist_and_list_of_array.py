# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    a = np.zeros(2000000)
    parts = [a.tolist() for i in range(30)]
    more = [list(a) for i in range(30)]
    return target_position - gripper_position + 0.0 * len(parts) + 0.0 * len(more)
