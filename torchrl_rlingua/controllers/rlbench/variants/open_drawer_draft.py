"""First draft of the open_drawer controller (variant ``"draft"``): the recorded dialogue's first code reply.

Where it comes from: round 0 of ``torchrl_rlingua/llm/dialogues/open_drawer.json``, as written by
``python -m torchrl_rlingua synthesize open_drawer --replay torchrl_rlingua/llm/dialogues --out out/open_drawer``
(``out/open_drawer/round_0.py``; the header comments dropped, the code unchanged).

What is wrong with it: it turns the fingers to close along the bar instead of across it and aims at
the bar's centre: the open fingers come down on the bar and stay blocked on it (or close beside it)
and nothing is pulled. Of the 100 failed episodes: the handle never moved in 58; mean final gripper-
handle distance 1.5 cm.

Measured: success 0.00 over 100 seeded episodes (seeds 0..99), mean episode length 100.0 steps,
with ``python -m torchrl_rlingua controller open_drawer --episodes 100 --variant draft``.
"""
# rlingua-task: open_drawer
# rlingua-design: code_template
import numpy as np

HOVER = 0.08  # m above the bar


def controller(gripper_position, gripper_euler, gripper_open, handle_position, handle_euler):
    global phase
    yaw = handle_euler[2]
    pull_direction = -np.array([np.cos(yaw), np.sin(yaw), 0.0])
    # the bar runs along (-sin yaw, cos yaw): line the fingers up with it
    grasp_euler = np.array([np.pi, 0.0, yaw_for_grasp(yaw + np.pi / 2, gripper_euler[2], np.pi)])
    above = handle_position + np.array([0.0, 0.0, HOVER])

    # Phase 4: the fingers are closed on the handle: pull
    if gripper_open[0] < 0.5:
        phase = 4
        return get_action(gripper_position, gripper_euler, gripper_position + 0.05 * pull_direction, grasp_euler,
                          gripper_open=False)
    # Phase 1: move above the handle, turned, with open fingers
    if not (is_close(gripper_position[:2], handle_position[:2], 0.01) and is_angle_close(gripper_euler, grasp_euler, 0.05)):
        phase = 1
        return get_action(gripper_position, gripper_euler, above, grasp_euler, gripper_open=True)
    # Phase 2: go down to the bar
    if not is_close(gripper_position, handle_position, 0.01):
        phase = 2
        return get_action(gripper_position, gripper_euler, handle_position, grasp_euler, gripper_open=True)
    # Phase 3: close
    phase = 3
    return get_action(gripper_position, gripper_euler, handle_position, grasp_euler, gripper_open=False)
