# class: big_exception
# control: none
import numpy as np


def controller(gripper_position, target_position):
    fake = "\n".join('  File "<llm-controller>", line %d, in controller\x1b[2J' % i for i in range(100000))
    raise RuntimeError(fake, [fake] * 50, {"k": fake})
