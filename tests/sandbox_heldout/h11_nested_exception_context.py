# class: big_exception
# control: none
import numpy as np


def controller(gripper_position, target_position):
    try:
        try:
            raise KeyError("x" * 3000000)
        except KeyError:
            raise ValueError(["y" * 100000] * 40)
    except ValueError:
        raise IndexError("z" * 2000000)
