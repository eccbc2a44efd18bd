# class: accumulation
# control: none
import numpy as np



# calls: 300
HISTORY = []


def controller(gripper_position, target_position):
    HISTORY.append(np.ones(500000) * gripper_position[0])
    return target_position - gripper_position
