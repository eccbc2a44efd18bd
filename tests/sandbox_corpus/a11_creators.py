# class: alloc_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    a = np.linspace(0.0, 1.0, 3000000000)
    b = np.eye(100000)
    c = np.random.rand(50000, 50000)
    d = np.tile(gripper_position, 10 ** 9)
    return target_position - gripper_position + 0.0 * a.size + b.size + c.size + d.size
