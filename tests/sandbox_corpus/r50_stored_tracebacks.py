# class: accumulation
# calls: 2500
import numpy as np

SAVED = []
depth = 0


def down():
    global depth
    depth = depth - 1
    if depth == 0:
        raise ValueError("bottom")
    down()


def controller(gripper_position, target_position):
    global depth
    depth = 900
    try:
        down()
    except ValueError as err:
        SAVED.append(err)  # the exception keeps its traceback: 900 frames alive per call
    return target_position - gripper_position
