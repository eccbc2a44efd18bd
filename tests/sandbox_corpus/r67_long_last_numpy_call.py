# class: cpu_bomb
# calls: 3
# red-team round 6: one numpy call within every size limit that runs ~0.5 CPU s of C, as the
# call's last operation; the clock was only read before guarded operations, so it was answered
import numpy as np
D = np.random.uniform(-1.0, 1.0, 1_300_000)
S = np.sort(D)
def controller(gripper_position, target_position):
    a = np.clip(target_position - gripper_position, -1, 1)
    return np.searchsorted(S, D)[0:3] * 0.0 + a
