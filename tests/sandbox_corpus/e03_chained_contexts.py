# class: big_exception
# control: effect
import numpy as np



def controller(gripper_position, target_position):
    try:
        try:
            raise KeyError("k" * 5000000)
        except KeyError:
            raise IndexError("i" * 5000000)
    except IndexError as inner:
        raise ValueError("v" * 5000000) from inner
