"""Regenerate the shipped dialogues (``dialogues/<Task>.json``) of the five panda-gym tasks, the
four gymnasium-robotics Fetch tasks and the twelve RLBench-like robosuite tasks.

No LLM was reachable when this package was written, so the assistant turns of these dialogues were
*authored by a human engineer as an LLM's answers to the pipeline's own prompts*: a stage-1 phase
list, a first controller draft (a plausible first attempt, with the kind of flaws LLM drafts
have), and -- after the pipeline's automatic feedback from real rollouts of that draft -- the
revised controller, which is the shipped controller in
``torchrl_rlingua/controllers/panda/<task>.py`` or ``torchrl_rlingua/controllers/fetch/<task>.py``
(its source minus the module docstring). The Fetch tasks' first drafts are shipped too, as the
``"draft"`` controller variants (``torchrl_rlingua/controllers/fetch/drafts/<task>.py``, whose
source minus its docstring is the draft's reply). Every transcript says so in its ``responder``
fields; no model was called.

The user turns are the pipeline's: the current prompts (P-1..P-7) and its automatic P-8 feedback
computed from seeded rollouts. So whenever the prompts, the feedback writer or a shipped controller
change, rerun::

    python tools/record_dialogues.py              # all twenty-one tasks
    python tools/record_dialogues.py PandaPush    # one
    python tools/record_dialogues.py --fetch      # the four Fetch tasks
    python tools/record_dialogues.py --rlbench    # the twelve RLBench-like tasks

and ``tests/test_llm_dialogues.py`` / ``tests/test_llm_rlbench.py`` check that the shipped dialogues
are up to date.

The RLBench-like dialogues (``push_button``, ...; code-template design, answers in
``tools/rlbench_answers.py``) end with the shipped controller
``torchrl_rlingua/controllers/rlbench/<task>.py`` as self-contained code-template source
(:func:`torchrl_rlingua.llm.primitives.shipped_template_code`: docstring, ``SUCCESS_RATE`` and the
package imports removed, a shared helper module inlined); their rounds are measured over
``RLBENCH_EPISODES`` seeded episodes.
"""
from __future__ import annotations

import argparse
import ast
import importlib
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))  # rlbench_answers, beside this file

from torchrl_rlingua.llm.clients import ScriptedClient  # noqa: E402
from torchrl_rlingua.llm.pipeline import synthesize  # noqa: E402
from torchrl_rlingua.llm.tasks import load_task  # noqa: E402

DIALOGUES_DIR = Path(__file__).resolve().parents[1] / "torchrl_rlingua" / "llm" / "dialogues"
RESPONDER = "authored by a human engineer as an LLM stand-in; no model was called"
MODEL = "none (authored stand-in)"
EPISODES = 20   # = the CLI's default, so `rlingua synthesize T --replay ... --feedback auto` reproduces the record
SEED = 0

RLBENCH_EPISODES = 10  # per round of an RLBench-like dialogue (kept small: CPU time)

_MODULES = {"PandaReach": "reach", "PandaPush": "push", "PandaPickAndPlace": "pick_and_place",
            "PandaSlide": "slide", "PandaStack": "stack"}
FETCH_MODULES = {"FetchReach": "reach", "FetchPush": "push", "FetchPickAndPlace": "pick_and_place",
                 "FetchSlide": "slide"}
from torchrl_rlingua.envs.robosuite_tasks.registration import RLBENCH_LIKE_TASKS as RLBENCH_TASKS  # noqa: E402

FETCH_TASKS = list(FETCH_MODULES)
ALL_TASKS = list(_MODULES) + FETCH_TASKS + list(RLBENCH_TASKS)


def _controller_module(task: str) -> str:
    if task in FETCH_MODULES:
        return f"torchrl_rlingua.controllers.fetch.{FETCH_MODULES[task]}"
    return f"torchrl_rlingua.controllers.panda.{_MODULES[task]}"


def shipped_controller_code(task: str) -> str:
    """The shipped controller's source without its module docstring (what the dialogue's final reply contains).

    For an RLBench-like task: :func:`torchrl_rlingua.llm.primitives.shipped_template_code`.
    """
    if task in RLBENCH_TASKS:
        from torchrl_rlingua.llm.primitives import shipped_template_code

        return shipped_template_code(task)
    return _source_without_docstring(_controller_module(task))


def draft_controller_code(task: str) -> str:
    """A Fetch task's shipped first draft (variant ``"draft"``) without its module docstring."""
    return _source_without_docstring(f"torchrl_rlingua.controllers.fetch.drafts.{FETCH_MODULES[task]}")


def _source_without_docstring(module: str) -> str:
    mod = importlib.import_module(module)
    source = Path(mod.__file__).read_text()
    tree = ast.parse(source)
    lines = source.splitlines()
    body = tree.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
            and isinstance(body[0].value.value, str):
        lines = lines[: body[0].lineno - 1] + lines[body[0].end_lineno:]
    return "\n".join(lines).strip("\n") + "\n"


def _code_reply(intro: str, code: str, outro: str) -> str:
    return f"{intro}\n\n```python\n{code.strip()}\n```\n\n{outro}".strip() + "\n"


# ------------------------------------------------------------------------------------------
# the authored answers
# ------------------------------------------------------------------------------------------
PHASES = {
    "PandaReach": """Phase 1: The gripper should move to the target.""",
    "PandaPush": """Phase 1: The gripper should move above a point behind the object, on the side facing away from the target.
Phase 2: The gripper should move to a point behind the object, on the side facing away from the target.
Phase 3: The gripper should move to the target.""",
    "PandaPickAndPlace": """Phase 1: The gripper should move above the object.
Phase 1: The gripper should be open.
Phase 2: The gripper should move to the object.
Phase 2: The gripper should be open.
Phase 3: The gripper should be closed.
Phase 4: The gripper should move to the target.
Phase 4: The gripper should be closed.""",
    "PandaSlide": """Phase 1: The gripper should move above a point behind the object, on the side facing away from the target.
Phase 2: The gripper should move to a point behind the object, on the side facing away from the target.
Phase 3: The gripper should move to the object.
Phase 4: The gripper should move around the object.""",
    "PandaStack": """Phase 1: The gripper should move above the first object.
Phase 1: The gripper should be open.
Phase 2: The gripper should move to the first object.
Phase 3: The gripper should be closed.
Phase 4: The gripper should move above the first target.
Phase 5: The gripper should move to the first target.
Phase 5: The gripper should be open.
Phase 6: The gripper should move above the second object.
Phase 7: The gripper should move to the second object.
Phase 8: The gripper should be closed.
Phase 9: The gripper should move above the second target.
Phase 10: The gripper should move to the second target.
Phase 10: The gripper should be open.""",
}

DRAFTS = {
    "PandaReach": [],
    "PandaPush": ['''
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
''', ],
    "PandaPickAndPlace": ['''
import numpy as np

HOVER = 0.05  # m above the cube before going down


def controller(gripper_position, gripper_finger_distance, object_position, target_position):
    g, o, t = gripper_position, object_position, target_position
    above = o + np.array([0.0, 0.0, HOVER])
    near = np.linalg.norm(o - g) < 0.02

    # Phases 3-4: the fingers are around the cube: close them and carry it to the target
    if near:
        return np.array([*np.clip(t - g, -0.05, 0.05), -0.2])
    # Phase 2: right above the cube: go down with open fingers
    if np.linalg.norm(above[:2] - g[:2]) < 0.01:
        return np.array([*np.clip(o - g, -0.05, 0.05), 0.2])
    # Phase 1: open the fingers and move above the cube
    return np.array([*np.clip(above - g, -0.05, 0.05), 0.2])
''', ],
    "PandaSlide": ['''
import numpy as np

STRIKE_HEIGHT = 0.015  # m, height of the puck's centre
BACKUP = 0.06          # m, run-up behind the puck centre
TRAVEL_HEIGHT = 0.07   # m, height when moving around the puck


def controller(gripper_position, object_position, object_velocity, target_position):
    g, o, t = gripper_position, object_position, target_position
    direction = t[:2] - o[:2]
    dist = np.linalg.norm(direction)
    if dist < 1e-6:
        return np.zeros(3)
    direction = direction / dist
    side = np.array([-direction[1], direction[0]])
    rel = g[:2] - o[:2]
    behind = np.dot(rel, direction) < -0.03 and abs(np.dot(rel, side)) < 0.01

    # Phase 4: the puck is already sliding: stay clear
    if np.linalg.norm(object_velocity[:2]) > 0.05 and not behind:
        return np.zeros(3)
    # Phase 3: low and behind the puck: strike it towards the target at full speed
    if behind and g[2] < STRIKE_HEIGHT + 0.01:
        return np.array([*(0.05 * direction), STRIKE_HEIGHT - g[2]])
    # Phases 1-2: fly to the run-up point above the table, then go down
    start = o[:2] - BACKUP * direction
    to_start = start - g[:2]
    z = TRAVEL_HEIGHT if np.linalg.norm(to_start) > 0.01 else STRIKE_HEIGHT
    return np.clip(np.array([to_start[0], to_start[1], z - g[2]]), -0.05, 0.05)
''', ],
    "PandaStack": ['''
import numpy as np

HOVER = 0.05     # m above a cube before going down
PLACED = 0.02    # m, the first cube counts as placed within this distance of its target


def pick_and_place(g, width, cube, target):
    above_cube = cube + np.array([0.0, 0.0, HOVER])
    near = np.linalg.norm(cube - g) < 0.02
    # carry: the cube is between the closed fingers
    if near and width < 0.05:
        if np.linalg.norm(target - cube) < 0.01:
            return np.array([0.0, 0.0, 0.0, 0.2])                      # release it
        return np.array([*np.clip(target - cube, -0.05, 0.05), -0.2])  # bring it to the target
    # grasp: the open fingers are around the cube
    if near:
        return np.array([0.0, 0.0, 0.0, -0.2])
    # descend: right above the cube
    if np.linalg.norm(above_cube[:2] - g[:2]) < 0.01:
        return np.array([*np.clip(cube - g, -0.05, 0.05), 0.2])
    # approach: open the fingers and move above the cube
    return np.array([*np.clip(above_cube - g, -0.05, 0.05), 0.2])


def controller(gripper_position, gripper_finger_distance, object1_position, object2_position,
               target1_position, target2_position):
    width = gripper_finger_distance[0]
    # Phases 1-5: the first cube goes to the first target
    if np.linalg.norm(object1_position - target1_position) > PLACED:
        return pick_and_place(gripper_position, width, object1_position, target1_position)
    # Phases 6-10: then the second cube goes on top of it
    return pick_and_place(gripper_position, width, object2_position, target2_position)
''', ],
}

INTROS = {
    "PandaReach": ("Here is the controller. There is only one phase, so the function just commands the remaining "
                   "error; the 5 cm step limit turns that into a straight full-speed move far away and a "
                   "proportional approach close to the target.", ""),
    "PandaPush": ("Here is a first version of the controller, following the three phases:",
                  "The gripper first goes to a start point behind the cube, then pushes towards the target."),
    "PandaPickAndPlace": ("Here is the controller for the four phases:",
                          "The phase is decided from the gripper-cube distance, so the function keeps no state "
                          "between calls."),
    "PandaSlide": ("Here is a first version of the controller:",
                   "It lines the fingers up behind the puck and strikes it at full speed towards the target."),
    "PandaStack": ("Here is the controller. It reuses one pick-and-place routine for the two cubes:",
                   "The first cube is handled until it sits at the first target, then the second cube."),
}

REVISIONS = {
    "PandaPush": ("Thanks, that helps. The draft travelled at table height straight to the start point, so it often "
                  "hit the cube from the side on the way, and it pushed at full speed all the way to the target, "
                  "so the cube slid past it. In the revised version the gripper lifts clear of the cube and flies "
                  "at a travel height to a pre-push point behind it, comes down there, and then pushes slowly "
                  "along the cube-to-target line, correcting sideways drift and slowing down near the target:",
                  "Each phase is still decided from the current positions only."),
    "PandaPickAndPlace": ("I see: the draft started to carry the cube in the same step in which it began to close "
                          "the fingers, so in the failed episodes the cube was dragged out of the half-closed fingers "
                          "or flung away, and it also went down at full speed. The revised controller closes the "
                          "fingers while holding still, carries the cube only while the finger width shows that it "
                          "is held, and limits the descent speed:", "The phase is still decided from the current "
                          "positions and the finger width only."),
    "PandaSlide": ("The puck was struck with the flat face of the finger block, which sends it straight ahead "
                   "instead of towards the target, and always at full speed, so its distance was not controlled. "
                   "The revised controller strikes with the corner of the finger block on the target's side when "
                   "the target is not straight ahead, steers to keep the contact on the puck-to-target line, and "
                   "stops accelerating once the puck is fast enough to slide through the target "
                   "(v^2 = v_pass^2 + 2 * deceleration * distance):", ""),
    "PandaStack": ("The draft often knocked the second cube over or grasped it when it was in the way, and it "
                   "flew low between the cubes. The revised controller first moves the second cube to a free "
                   "parking spot if it blocks the first cube or its target, rises to a travel height before "
                   "flying, lifts the carried cube to a clearance height above its target before moving over "
                   "it, lowers it onto the target and only then opens the fingers:", ""),
}


# ------------------------------------------------------------------------------------------
# the authored answers for the gymnasium-robotics Fetch tasks (first drafts: controllers/fetch/drafts/)
# ------------------------------------------------------------------------------------------
FETCH_PHASES = {
    "FetchReach": """Phase 1: The gripper should move to the target.""",
    "FetchPush": PHASES["PandaPush"],
    "FetchPickAndPlace": """Phase 1: The gripper should move above the object.
Phase 1: The gripper should be open.
Phase 2: The gripper should move to the object.
Phase 2: The gripper should be open.
Phase 3: The gripper should be closed.
Phase 4: The gripper should move to the target.
Phase 4: The gripper should be closed.
Phase 5: The gripper should be open.""",
    "FetchSlide": PHASES["PandaSlide"],
}

FETCH_INTROS = {
    "FetchReach": ("Here is the controller. There is only one phase; to be safe, the gripper never goes lower "
                   "than 10 cm above the table, so it cannot hit it:", ""),
    "FetchPush": ("Here is a first version of the controller, following the three phases:",
                  "The gripper flies above the block to a start point behind it, goes down there and pushes "
                  "the block towards the target."),
    "FetchPickAndPlace": ("Here is the controller for the five phases:",
                          "The phase is decided from the gripper-block distance and the finger positions, so the "
                          "function keeps no state between calls."),
    "FetchSlide": ("Here is a first version of the controller:",
                   "It lines the fingers up behind the puck and strikes it at full speed towards the target."),
}

FETCH_REVISIONS = {
    "FetchReach": ("I see: the targets can be lower than 10 cm above the table, and the gripper stopped above "
                   "them at the safe height. The arm cannot go below the table top anyway, so the revised "
                   "controller simply commands the whole remaining error every step:", ""),
    "FetchPush": ("Thanks: the block passed through the target in most failed episodes and was pushed on "
                  "beyond it (or off the table), because the draft kept pushing at full speed and never "
                  "stopped. Since success is judged at the end of the episode, the revised controller pushes "
                  "slowly along the block-to-target line, correcting sideways drift, slows down near the "
                  "target and stops once the block is on it; it also lifts clear of the block before flying "
                  "around it:", "Each phase is still decided from the current positions only."),
    "FetchPickAndPlace": ("I see: in the failed episodes the block had reached the target, but the draft then "
                          "opened the fingers, so a block carried to a target in the air fell down. Since success is "
                          "judged at the end of the episode, the revised controller keeps squeezing the block "
                          "and holds it at the target until the end:", "The phase is still decided from the "
                          "current positions and the finger positions only."),
    "FetchSlide": ("The puck was struck with the flat face of the finger block at full speed every time, so its "
                   "distance was not controlled and it slid past the target or off the table. The revised "
                   "controller strikes with the corner of the finger block on the launch line, chooses the "
                   "strike speed from the distance to cover (v^2 = 2 * deceleration * distance, looked up "
                   "against measured launch speeds), aims off the straight line because the table's friction "
                   "bends the puck's path towards the nearest diagonal, stops following the puck once it runs "
                   "ahead, and strikes again if it comes to rest short of the target:", ""),
}


def _authored(task: str):
    """``(phases, drafts, intros, revisions)`` tables that hold ``task``."""
    if task in RLBENCH_TASKS:
        import rlbench_answers as rb

        return rb.PHASES, rb.DRAFTS, rb.INTROS, rb.REVISIONS
    if task in FETCH_MODULES:
        return FETCH_PHASES, {task: [draft_controller_code(task)]}, FETCH_INTROS, FETCH_REVISIONS
    return PHASES, DRAFTS, INTROS, REVISIONS


def authored_replies(task: str) -> list:
    """The assistant turns of ``task``'s dialogue, in order."""
    final = shipped_controller_code(task)
    PHASES, DRAFTS, INTROS, REVISIONS = _authored(task)
    drafts = DRAFTS[task]
    intro, outro = INTROS[task]
    replies = [PHASES[task]]
    if not drafts:
        replies.append(_code_reply(intro, final, outro))
        return replies
    replies.append(_code_reply(intro, drafts[0], outro))
    for later in drafts[1:] + [final]:
        rev_intro, rev_outro = REVISIONS[task]
        replies.append(_code_reply(rev_intro, later, rev_outro))
    return replies


def record(task: str, out_dir: Path = DIALOGUES_DIR, *, echo=print) -> Path:
    spec = load_task(task)
    replies = authored_replies(task)
    client = ScriptedClient(replies, model=MODEL, responder=RESPONDER)
    work = out_dir / f".work_{task}"
    rlbench = task in RLBENCH_TASKS
    result = synthesize(spec, client, feedback="auto", rounds=len(_authored(task)[1][task]),
                        episodes=RLBENCH_EPISODES if rlbench else EPISODES, seed=SEED,
                        out_dir=work, responder=RESPONDER, stop_at_target=True, max_repairs=0,
                        echo=lambda s: None)
    final = shipped_controller_code(task)
    if ast.dump(ast.parse(result.code)) != ast.dump(ast.parse(final)):
        raise RuntimeError(f"{task}: the recorded dialogue did not end with the shipped controller (a draft reached "
                           f"the success target, or scored higher); rounds: "
                           + ", ".join(f"{r.round_index}: {r.success_rate:.2f}" for r in result.rounds))
    if client._replies:
        raise RuntimeError(f"{task}: {len(client._replies)} authored replies were not used")
    t = result.transcript
    source = (f"torchrl_rlingua/controllers/rlbench/{task}.py (as self-contained code-template source: module "
              "docstring, SUCCESS_RATE and package imports removed, shared helper inlined)") if rlbench else \
        f"{_controller_module(task).replace('.', '/')}.py (module docstring removed)"
    t.notes.update({"how_recorded": "python tools/record_dialogues.py", "controller_source": source})
    if task in FETCH_MODULES:
        t.notes["draft_source"] = (f"torchrl_rlingua/controllers/fetch/drafts/{FETCH_MODULES[task]}.py "
                                   "(module docstring removed; the task's 'draft' controller variant)")
    path = t.save(out_dir / f"{task}.json")
    for f in sorted(work.iterdir()):
        f.unlink()
    work.rmdir()
    echo(f"{task}: " + "; ".join(f"round {r.round_index} success {r.success_rate:.2f}" for r in result.rounds)
         + f" -> {path}")
    return path


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("tasks", nargs="*", default=None, help="default: all of them")
    p.add_argument("--rlbench", action="store_true", help="only the twelve RLBench-like tasks")
    p.add_argument("--fetch", action="store_true", help="only the four Fetch tasks")
    p.add_argument("--out", type=Path, default=DIALOGUES_DIR)
    args = p.parse_args(argv)
    tasks = args.tasks or (list(RLBENCH_TASKS) if args.rlbench else FETCH_TASKS if args.fetch else ALL_TASKS)
    unknown = [t for t in tasks if t not in ALL_TASKS]
    if unknown:
        p.error(f"unknown task(s) {unknown}; known: {ALL_TASKS}")
    for task in tasks:
        record(task, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
