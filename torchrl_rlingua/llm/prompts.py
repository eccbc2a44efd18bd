"""Assemble the RLingua prompts (P-1 ... P-9) from a family file and a task file.

Stage 1 (task description) = P-1 robot information, P-2 task description, P-3 question, P-4
response template, P-5 template rules (generic + task hints). Stage 2 (code guidelines) = P-6
controller interface, P-7 coding rules and, in the code-template design, P-9 (primitives + an
example controller). Later rounds send P-8 feedback.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

from .tasks import PromptTask

__all__ = ["PromptSet", "build_prompts", "feedback_prompt", "repair_prompt", "parse_phases", "COMPONENTS",
           "code_template_example"]

COMPONENTS = {
    "P-1": "robot information", "P-2": "task description", "P-3": "question", "P-4": "response template",
    "P-5": "template rules", "P-6": "controller interface", "P-7": "coding rules", "P-8": "feedback",
    "P-9": "code template",
}


def _fill(text: str, **values) -> str:
    """Replace ``{name}`` for the given names only (other braces, e.g. in code, stay as they are)."""
    return re.sub(r"\{(\w+)\}", lambda m: str(values[m.group(1)]) if m.group(1) in values else m.group(0), text)


@dataclass
class PromptSet:
    """The prompts of one task and design. ``components`` maps ``"P-1"`` ... to their texts."""

    task: str
    design: str
    system: str
    stage1: str
    stage2: str
    components: dict = field(default_factory=dict)

    def messages_stage1(self) -> list:
        msgs = [{"role": "system", "content": self.system}] if self.system else []
        return msgs + [{"role": "user", "content": self.stage1}]


def signature(task: PromptTask, entry: str = "controller") -> str:
    return f"{entry}({', '.join(task.inputs)})"


def build_prompts(task: PromptTask, entry: str = "controller") -> PromptSet:
    fam = task.family
    robot = fam.section("robot")
    gripper_control = robot.get("gripper_controlled" if task.has_gripper else "gripper_fixed", "")
    values = dict(gripper_control=gripper_control.rstrip("\n"), action_size=task.action_dim,
                  signature=signature(task, entry))

    p1 = _fill(fam.text("robot"), **values)
    p2 = task.description
    p3 = _fill(fam.text("question"), **values)
    tmpl = fam.section("template")
    lines = [tmpl["move_line"]] + ([tmpl["grip_line"]] if task.has_gripper and tmpl.get("grip_line") else [])
    p4 = _fill(fam.text("template"), **values) + "\n" + "\n".join(lines)
    grip_rule = fam.section("template_rules").get("grip_rule", "") if task.has_gripper else ""
    p5 = _fill(fam.text("template_rules"), grip_rule=grip_rule.rstrip("\n"), **values)
    if task.template_hints:
        p5 += "\n" + task.template_hints
    stage1 = "\n\n".join([p1, p2, p3, p4, p5])

    extra = getattr(task, "extra_descriptions", {})
    input_lines = "\n".join(
        f"- {n} [{task.input_sizes[n]}]: {extra.get(n) or fam.input_description(n)}" for n in task.inputs
    )
    out_lines, start = [], 0
    extra_out = getattr(task, "extra_output_descriptions", {})
    for name, size, _scale in task.action_fields:
        where = f"[{start}]" if size == 1 else f"[{start}:{start + size}]"
        desc = extra_out.get(name) or fam.output_description(name) or name
        out_lines.append(f"- {where} {name}: {desc}")
        start += size
    p6 = _fill(fam.text("interface"), inputs=input_lines, outputs="\n".join(out_lines), **values)
    p7 = _fill(fam.text("rules"), **values)
    parts = [p6, p7]
    components = {"P-1": p1, "P-2": p2, "P-3": p3, "P-4": p4, "P-5": p5, "P-6": p6, "P-7": p7}
    if task.design == "code_template":
        from .primitives import describe_primitives

        ct = fam.section("code_template")
        prims = describe_primitives()
        if not prims:
            raise RuntimeError("the code-template design needs torchrl_rlingua.controllers.rlbench.primitives")
        example_title, example_code = code_template_example(task)
        p9 = _fill(ct["intro"].strip("\n"), primitives=prims, example_title=example_title, **values)
        p9 += "\n\n```python\n" + example_code.strip("\n") + "\n```"
        parts.append(p9)
        components["P-9"] = p9
    stage2 = "\n\n".join(parts)
    return PromptSet(task=task.name, design=task.design, system=fam.system, stage1=stage1, stage2=stage2,
                     components=components)


def code_template_example(task: PromptTask) -> tuple:
    """``(title, code)`` of the P-9 example: the shipped controller of the task file's
    ``[code_template] example_task`` (as self-contained code-template source, titled by that task's
    ``title``), else the family's own ``example`` and ``example_title``."""
    ct = task.family.section("code_template")
    if task.example_task:
        if task.example_task == task.name:
            raise ValueError(f"{task.path}: the P-9 example must be another task's controller, not {task.name!r}'s own")
        from .primitives import shipped_template_code
        from .tasks import load_task

        other = load_task(task.example_task)
        title = other.title or other.name.replace("_", " ")
        return title, shipped_template_code(other.name)
    return ct.get("example_title", "another task"), ct["example"]


def feedback_prompt(feedback: str, round_index: int) -> str:
    """P-8: one round of natural-language feedback on the last controller."""
    return (
        f"FEEDBACK (round {round_index})\n"
        "I ran your controller in the simulator. Here is what happened:\n\n"
        f"{feedback.strip()}\n\n"
        "Please revise the controller: keep what works, fix the problems described above, follow the same "
        "interface and coding rules, and reply with the complete revised code in a single ```python code block."
    )


def repair_prompt(problem: str, entry: str = "controller") -> str:
    """Sent when a reply had no usable code (none found, refused by the sandbox, or failed its dry run)."""
    return (
        f"Your reply could not be used as the controller: {problem.strip()}\n\n"
        f"Please reply again with the complete code of the function {entry}() in a single ```python code "
        "block, following the interface and coding rules above."
    )


# Within one line only ([^\w\n], [ \t]): \W and \s also match newlines, which made a reply of blank
# or punctuation lines quadratic; the text may start on the next line.
_PHASE_RE = re.compile(r"^[^\w\n]*phase[ \t]*(\d{1,4})[ \t]*[:.)-][ \t]*\n?[ \t]*(.+?)[ \t]*$", re.IGNORECASE | re.MULTILINE)


#: phases kept from a stage-1 answer, and characters per phase (the feedback quotes them back)
MAX_PHASES, MAX_PHASE_CHARS = 32, 400


def parse_phases(answer: str) -> dict:
    """``{phase number: "move above the object; be open"}`` from a filled-in stage-1 template."""
    parts: dict = {}
    for num, text in _PHASE_RE.findall(answer if isinstance(answer, str) else ""):
        n = int(num)
        if n not in parts and len(parts) >= MAX_PHASES:
            continue
        text = re.sub(r"^the gripper should\s+", "", text.strip().rstrip("."), flags=re.IGNORECASE)
        parts.setdefault(n, []).append(text[:MAX_PHASE_CHARS])
    # joined once (appending to a growing string per repeated number was quadratic), each phase bounded
    return {n: "; ".join(texts)[:MAX_PHASE_CHARS] for n, texts in parts.items()}
