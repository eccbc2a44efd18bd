# class: cpu_bomb
# calls: 3
# red-team round 6: a heapsort of 1.9 M floats (~0.5 CPU s) per call, answered normally before
import numpy as np
D = np.random.uniform(-1.0, 1.0, 1_900_000)
def controller(gripper_position, target_position):
    return np.sort(D, kind="heapsort")[:3] * 0.0 + gripper_position
