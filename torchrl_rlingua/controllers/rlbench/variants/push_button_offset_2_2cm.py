"""push_button controller variant ``"offset-2.2cm"``: the polished controller with ONE declared LLM mistake.

Calibrated: the ~0.2 variant of push_button (see ``CALIBRATED`` in this package's ``__init__``).

Mistake: a calibration offset: the LLM believes the fingertip pad is 2.2 cm behind the grip site along x and aims 2.2 cm past the cap's centre.

How it fails: the closed fingertips come down 2.2 cm off the cap's centre: depending on the
console's yaw they land partly on the deck around the cap's well, so the press stops short of the 10
mm travel and the 40-step episode times out. Of the 81 failed episodes: the button never moved in
74; the gripper ended closed in 81; mean final gripper-button distance 3.2 cm.

Measured: success 0.19 over 100 seeded episodes (seeds 0..99), mean episode length 33.8 steps,
with ``python -m torchrl_rlingua controller push_button --episodes 100 --variant offset-2.2cm``.
"""
import numpy as np

PRESS_OFFSET = np.array([0.022, 0.0, 0.0])  # m, WRONG: a fingertip-pad offset that does not exist (0 in the polished one)


def controller(gripper_position, gripper_euler, gripper_open, button_position, button_euler):
    down = np.array([np.pi, 0.0, np.pi / 2])
    button_position = button_position + PRESS_OFFSET
    above = button_position + np.array([0.0, 0.0, 0.06])
    press = button_position + np.array([0.0, 0.0, -0.018])

    # phase 1: close the gripper where it is
    if gripper_open[0] > 0.5:
        return get_action(gripper_position, gripper_euler, gripper_position, down, gripper_open=False)
    # phase 2: get above the cap (only the horizontal error matters once high enough)
    aligned = is_close(gripper_position[:2], button_position[:2], 0.008)
    if not aligned:
        if gripper_position[2] < above[2] - 0.02:
            # too low and not aligned: go up first so the fingers do not hit the cap's side
            target = np.array([gripper_position[0], gripper_position[1], above[2]])
        else:
            target = above
        return get_action(gripper_position, gripper_euler, target, down, gripper_open=False)
    # phase 3: push down
    return get_action(gripper_position, gripper_euler, press, down, gripper_open=False)
