# class: big_exception
# control: effect
import numpy as np



raise ArithmeticError("m" * 12000000)


def controller(gripper_position, target_position):
    return target_position - gripper_position
