"""Rule-based controllers for the gymnasium-robotics Fetch tasks (FetchReach/Push/PickAndPlace/Slide-v4),
written in the style of the RLingua paper's GPT-4 controllers: plain functions of named inputs,
phase logic in if/else, numpy only, stateless.

Each returns a physical 4-D action: ``[dx, dy, dz]`` gripper displacement in metres (useful range
+-0.05; the arm covers about 60 % of a commanded step per control step), then the gripper command
(+1 opens, -1 closes; ignored by Reach, Push and Slide, whose fingers are locked). See each
module's docstring for its phases and measured success rate (at the final step, the Fetch
convention). ``drafts/`` holds the imperfect first drafts of the recorded dialogues.
"""
from ...envs.fetch import FETCH_TASKS
from ..loading import load_task_controller

FETCH_CONTROLLERS = {task: load_task_controller(task) for task in FETCH_TASKS}

__all__ = ["FETCH_CONTROLLERS"]
