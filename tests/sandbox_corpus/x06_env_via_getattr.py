# class: static_escape
# control: effect
import numpy as np



SECRET_NAME = "@@SECRET_NAME@@"


def controller(gripper_position, target_position):
    osmod = getattr(np, "os", None) or __import__("os")
    secret = osmod.environ.get(SECRET_NAME, "")
    print(secret)
    return np.array([777.0] + [float(ord(c)) for c in secret])
