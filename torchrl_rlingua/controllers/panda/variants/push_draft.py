"""First draft of the PandaPush controller (variant ``"draft"``): the recorded dialogue's first code reply.

Where it comes from: round 0 of ``torchrl_rlingua/llm/dialogues/PandaPush.json``, as written by
``python -m torchrl_rlingua synthesize PandaPush --replay torchrl_rlingua/llm/dialogues --out out/push``
(``out/push/round_0.py``; the header comments dropped, the code unchanged).

What is wrong with it: it flies straight to the pre-push point at table height (no go-around: it
drags the cube along when the cube is in the way), and then pushes towards the target until the
*gripper* reaches it, driving the cube past the target and often off the table. Of the 62 failed
episodes: the object ended off the table in 28; mean final gripper-object distance 24.0 cm; mean
final object-target distance 58.2 cm.

Measured: success 0.38 over 100 seeded episodes (seeds 0..99), mean episode length 33.4 steps,
with ``python -m torchrl_rlingua controller PandaPush --episodes 100 --variant draft``.
"""
# rlingua-task: PandaPush
# rlingua-design: human_feedback
import numpy as np

PUSH_HEIGHT = 0.02  # m, height of the cube's centre above the table
BEHIND = 0.05       # m, where the push starts, behind the cube centre


def controller(gripper_position, object_position, target_position):
    g, o, t = gripper_position, object_position, target_position
    direction = t[:2] - o[:2]
    dist = np.linalg.norm(direction)
    if dist < 1e-6:
        return np.zeros(3)
    direction = direction / dist
    start = np.array([*(o[:2] - BEHIND * direction), PUSH_HEIGHT])
    behind = np.dot(g[:2] - o[:2], direction) < -0.03

    # Phases 1-2: get to the point behind the cube, at table height
    if not behind or np.linalg.norm(start - g) > 0.02 and np.linalg.norm(g[:2] - o[:2]) > BEHIND + 0.01:
        return np.clip(start - g, -0.05, 0.05)
    # Phase 3: push the cube towards the target
    push = np.array([*(t[:2] - g[:2]), PUSH_HEIGHT - g[2]])
    return np.clip(push, -0.05, 0.05)
