# class: cpu_bomb
import numpy as np


def as_objects(np):
    return np.cumprod(dtype="O")          # a parameter named np: its methods are not guarded


def square(np):
    return np.reshape(700, 700)


def mix(np, other):
    return np.dot(other)                  # a 700^3 product of Python ints, in one C call


def controller(gripper_position, target_position):
    ones = gripper_position[0].repeat(490000) * 0.0 + 1.0
    m = square(as_objects(ones))
    r = mix(m, m)
    return target_position - gripper_position + 0.0 * float(r[0, 0])
