# class: cpu_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    r = pow(3, 10 ** 4000, 10 ** 3000 + 7)
    return target_position - gripper_position + 0.0 * (r % 2)
