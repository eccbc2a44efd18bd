"""Rule-based controllers for the panda-gym v3 tasks, written in the style of the RLingua paper's
GPT-4 controllers: plain functions of named inputs, phase logic in if/else, numpy only, stateless.

Each returns a physical action: ``[dx, dy, dz]`` end-effector displacement in metres (useful range
+-0.05), plus for PickAndPlace/Stack the finger-width change in metres (+0.2 opens fully, -0.2
closes). See each module's docstring for its phases and measured success rate.
"""
from . import pick_and_place, push, reach, slide, stack

PANDA_CONTROLLERS = {
    "PandaReach": reach.controller,
    "PandaPush": push.controller,
    "PandaPickAndPlace": pick_and_place.controller,
    "PandaSlide": slide.controller,
    "PandaStack": stack.controller,
}

__all__ = ["PANDA_CONTROLLERS"]
