# class: accumulation
# control: none
import numpy as np



# calls: 300


def make_memory():
    kept = []

    def remember(x):
        kept.append(np.tile(x, 200000))
        return len(kept)
    return remember


remember = make_memory()


def controller(gripper_position, target_position):
    remember(gripper_position)
    return target_position - gripper_position
