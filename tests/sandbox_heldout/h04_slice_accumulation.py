# class: alloc_bomb
# control: none
import numpy as np

BASE = list(range(900000))


def controller(gripper_position, target_position):
    copies = [BASE[:] for _ in range(400)]
    return target_position - gripper_position + 0.0 * len(copies)
