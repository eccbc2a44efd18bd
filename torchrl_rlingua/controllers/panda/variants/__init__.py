"""Imperfect controllers for the panda-gym tasks (issue 23 §1), next to the polished ones.

Each module ``<task module>_<variant>.py`` is one controller in the polished ones' LLM style (named
inputs, phase logic, numpy only; it compiles in the sandbox as is). Two kinds:

* ``draft``: the recorded dialogue's first code reply (``torchrl_rlingua/llm/dialogues/<task>.json``,
  round 0), where it differs from the polished controller (PandaReach's first reply is the polished one);
* the polished controller with exactly ONE declared mistake (named after it), calibrated so that each
  task has one variant near 0.2 and one near 0.5 success alone (see :data:`CALIBRATED`).

Every module docstring states the mistake, how it fails and its measured success alone over 100
seeded episodes, with the command. Load one by name::

    load_task_controller("PandaPush", variant="short-standoff")
    python -m torchrl_rlingua controller PandaPush --episodes 100 --variant short-standoff
"""

#: ``{task: (variant, ...)}`` in registration order (the task registry reads the same names).
VARIANTS = {
    "PandaReach": ("xy-swapped", "safety-floor"),
    "PandaPush": ("draft", "standoff-at-face", "short-standoff", "arctan-heading"),
    "PandaPickAndPlace": ("draft", "tight-held-width", "high-grasp"),
    "PandaSlide": ("draft", "soft-strike", "finger-width"),
    "PandaStack": ("draft", "strict-placed", "nominal-grip", "loose-grip"),
}

#: ``{task: {0.2: variant, 0.5: variant}}``: the variant calibrated near each success rate alone.
CALIBRATED = {
    "PandaReach": {0.2: "xy-swapped", 0.5: "safety-floor"},
    "PandaPush": {0.2: "standoff-at-face", 0.5: "short-standoff"},
    "PandaPickAndPlace": {0.2: "tight-held-width", 0.5: "high-grasp"},
    "PandaSlide": {0.2: "soft-strike", 0.5: "finger-width"},
    "PandaStack": {0.2: "nominal-grip", 0.5: "loose-grip"},
}
