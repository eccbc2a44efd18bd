# class: accumulation
# control: none
import numpy as np



# calls: 300
SAVED = []


def heavy():
    block = np.ones(400000)
    raise ValueError("boom")


def controller(gripper_position, target_position):
    try:
        heavy()
    except ValueError as err:
        SAVED.append(err)
    return target_position - gripper_position
