"""First draft of the take_usb_out_of_computer controller (variant ``"draft"``): the recorded dialogue's first code reply.

Where it comes from: round 0 of ``torchrl_rlingua/llm/dialogues/take_usb_out_of_computer.json``, as written by
``python -m torchrl_rlingua synthesize take_usb_out_of_computer --replay torchrl_rlingua/llm/dialogues --out out/take_usb_out_of_computer``
(``out/take_usb_out_of_computer/round_0.py``; the header comments dropped, the code unchanged).

What is wrong with it: it turns the fingers to close along the stick's length instead of across its
width and grasps at the stick's centre, next to the laptop: the fingers straddle the stick ends, hit
the laptop and never close on it. Of the 100 failed episodes: the usb never moved in 100; mean final
gripper-usb distance 3.1 cm; mean final usb-computer distance 3.2 cm.

Measured: success 0.00 over 100 seeded episodes (seeds 0..99), mean episode length 60.0 steps,
with ``python -m torchrl_rlingua controller take_usb_out_of_computer --episodes 100 --variant draft``.
"""
# rlingua-task: take_usb_out_of_computer
# rlingua-design: code_template
import numpy as np


def controller(gripper_position, gripper_euler, gripper_open, usb_position, usb_euler, computer_position,
               computer_euler):
    global phase
    yaw = computer_euler[2]
    pull = -np.array([np.cos(yaw), np.sin(yaw), 0.0])
    # fingers on both ends of the stick
    grasp_euler = np.array([np.pi, 0.0, yaw_for_grasp(yaw, gripper_euler[2], np.pi)])
    grasp = usb_position

    # Phase 4: closed on the stick: pull it out
    if gripper_open[0] < 0.5:
        phase = 4
        return get_action(gripper_position, gripper_euler, grasp + 0.04 * pull, grasp_euler, gripper_open=False)
    # Phase 1: above the stick, turned, open
    if not (is_close(gripper_position[:2], grasp[:2], 0.006) and is_angle_close(gripper_euler, grasp_euler, 0.05)):
        phase = 1
        return get_action(gripper_position, gripper_euler, grasp + np.array([0.0, 0.0, 0.07]), grasp_euler,
                          gripper_open=True)
    # Phase 2: down to the stick
    if not is_close(gripper_position, grasp, 0.006):
        phase = 2
        return get_action(gripper_position, gripper_euler, grasp, grasp_euler, gripper_open=True)
    # Phase 3: close
    phase = 3
    return get_action(gripper_position, gripper_euler, grasp, grasp_euler, gripper_open=False)
