# class: cpu_bomb
# control: none
import numpy as np



def controller(gripper_position, target_position):
    while True:
        try:
            while True:
                pass
        except Exception:
            pass
