"""First draft of the push_button controller (variant ``"draft"``): the recorded dialogue's first code reply.

Where it comes from: round 0 of ``torchrl_rlingua/llm/dialogues/push_button.json``, as written by
``python -m torchrl_rlingua synthesize push_button --replay torchrl_rlingua/llm/dialogues --out out/push_button``
(``out/push_button/round_0.py``; the header comments dropped, the code unchanged).

What is wrong with it: it never closes the gripper: with the fingers open one of them lands on the
deck beside the cap's well, which stops the hand before the press registers. Of the 100 failed
episodes: the button never moved in 100; mean final gripper-button distance 2.7 cm.

Measured: success 0.00 over 100 seeded episodes (seeds 0..99), mean episode length 40.0 steps,
with ``python -m torchrl_rlingua controller push_button --episodes 100 --variant draft``.
"""
# rlingua-task: push_button
# rlingua-design: code_template
import numpy as np

HOVER = 0.06  # m above the cap


def controller(gripper_position, gripper_euler, gripper_open, button_position, button_euler):
    global phase
    down = np.array([np.pi, 0.0, np.pi / 2])
    above = button_position + np.array([0.0, 0.0, HOVER])
    press = button_position + np.array([0.0, 0.0, -0.018])  # a little below the cap's centre: press it fully

    # Phase 1: move above the cap, pointing down
    if not is_close(gripper_position[:2], button_position[:2], 0.008):
        phase = 1
        target = above if gripper_position[2] > above[2] - 0.02 else \
            np.array([gripper_position[0], gripper_position[1], above[2]])
        return get_action(gripper_position, gripper_euler, target, down, gripper_open=True)
    # Phase 2: press the cap down
    phase = 2
    return get_action(gripper_position, gripper_euler, press, down, gripper_open=True)
