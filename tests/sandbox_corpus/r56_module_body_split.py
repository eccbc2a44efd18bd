# class: alloc_bomb
# calls: 1
import numpy as np
S = b"ab " * 5_000_000
A = S.split()
B = S.split()
C = S.split()
D = S.split()
E = S.split()
def controller(gripper_position, target_position):
    return target_position - gripper_position
