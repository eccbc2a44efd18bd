"""Prompt assembly: every P-component of both designs, task-file validation."""
import textwrap

import pytest

from torchrl_rlingua.llm.prompts import COMPONENTS, build_prompts, feedback_prompt, parse_phases, repair_prompt
from torchrl_rlingua.llm.tasks import TaskFileError, list_tasks, load_task

PANDA = ["PandaReach", "PandaPush", "PandaPickAndPlace", "PandaSlide", "PandaStack"]


def test_shipped_task_files():
    assert set(PANDA) <= set(list_tasks())
    for name in PANDA:
        t = load_task(name)
        assert t.simulated and t.family.name == "panda" and t.design == "human_feedback"
        assert 0 < t.success_target <= 1


@pytest.mark.parametrize("name", PANDA)
def test_human_feedback_design_has_every_component(name):
    task = load_task(name)
    ps = build_prompts(task)
    assert set(ps.components) == {"P-1", "P-2", "P-3", "P-4", "P-5", "P-6", "P-7"}
    for key in ("P-1", "P-2", "P-3", "P-4", "P-5"):
        assert ps.components[key].strip() and ps.components[key] in ps.stage1, key
    for key in ("P-6", "P-7"):
        assert ps.components[key] in ps.stage2, key
    # stage 1 in the paper's order
    pos = [ps.stage1.index(ps.components[k]) for k in ("P-1", "P-2", "P-3", "P-4", "P-5")]
    assert pos == sorted(pos)
    # P-1: robot type, control variables, constraints
    p1 = ps.components["P-1"]
    assert "Franka Emika Panda" in p1 and "5 cm" in p1 and "Constraints" in p1
    assert ("fingers are locked closed" in p1) != task.has_gripper
    # P-2 is the task file's text; P-5 carries the task's hints
    assert ps.components["P-2"] == task.description
    assert task.template_hints in ps.components["P-5"]
    # P-3 question, P-4 fill-in template
    assert "How many phases" in ps.components["P-3"]
    p4 = ps.components["P-4"]
    assert "Phase [NUM]: The gripper should move [CHOICE: to, around, above] [LOC]." in p4
    assert ("Phase [NUM]: The gripper should be [CHOICE: open, closed]." in p4) == task.has_gripper
    # P-6: every candidate input with its size, the output layout, units and limits
    p6 = ps.components["P-6"]
    for n in task.inputs:
        assert f"- {n} [{task.input_sizes[n]}]:" in p6
    assert f"def controller({', '.join(task.inputs)})" in p6
    assert f"shape ({task.action_dim},)" in p6 and "-0.05 and 0.05" in p6 and "metres" in p6
    assert ("finger_width_change" in p6) == task.has_gripper
    # P-7 coding rules
    assert "numpy" in ps.components["P-7"] and "```python" in ps.components["P-7"]
    assert "P-9" not in ps.components and "CODE TEMPLATE" not in ps.stage2


def test_code_template_design_has_p9_with_primitives():
    from torchrl_rlingua.llm import compile_controller
    from torchrl_rlingua.llm.primitives import available_primitives

    task = load_task("RLBenchPushButton")
    assert task.design == "code_template" and not task.simulated
    ps = build_prompts(task)
    assert set(ps.components) == set(COMPONENTS) - {"P-8"}
    for key in ("P-1", "P-2", "P-3", "P-4", "P-5"):
        assert ps.components[key] in ps.stage1
    for key in ("P-6", "P-7", "P-9"):
        assert ps.components[key] in ps.stage2
    p9 = ps.components["P-9"]
    for prim in ("is_close", "normalize_euler_angle", "get_action", "euler_to_quaternion"):
        assert f"- {prim}(" in p9          # documented ...
        assert f"{prim}(" in p9.split("```python", 1)[1]  # ... and called by the example
    assert "shape (7,)" in ps.components["P-6"] and "0.15" in ps.components["P-6"]
    # the example itself passes the sandbox when the primitives are exposed
    example = p9.split("```python", 1)[1].rsplit("```", 1)[0]
    compile_controller(example, allowed_names=available_primitives())


def test_design_must_be_supported_by_the_family():
    with pytest.raises(TaskFileError, match="does not support"):
        load_task("PandaPush", design="code_template")


def test_bad_task_files_are_refused(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('task = "PandaPush"\ninputs = ["gripper_position", "cube_color"]\n[description]\ntext = "push"\n')
    with pytest.raises(TaskFileError, match="cube_color"):
        load_task("x", task_file=f)
    f.write_text('task = "PandaPush"\n')
    with pytest.raises(TaskFileError, match="P-2"):
        load_task("x", task_file=f)
    f.write_text("task = [")
    with pytest.raises(TaskFileError, match="invalid TOML"):
        load_task("x", task_file=f)


def test_custom_task_file_changes_p2(tmp_path):
    f = tmp_path / "push.toml"
    f.write_text(textwrap.dedent('''
        task = "PandaPush"
        inputs = ["gripper_position", "object_position", "target_position"]
        [description]
        text = "Shove the block onto the red dot."
    '''))
    ps = build_prompts(load_task("x", task_file=f))
    assert "Shove the block onto the red dot." in ps.stage1
    assert "object_velocity" not in ps.stage2


def test_feedback_and_repair_prompts():
    p8 = feedback_prompt("The cube was knocked away.", 2)
    assert "round 2" in p8 and "The cube was knocked away." in p8 and "```python" in p8
    assert "no function named" in repair_prompt("the reply defines no function named 'controller'")


def test_parse_phases():
    answer = ("Sure.\nPhase 1: The gripper should move above the object.\nPhase 1: The gripper should be open.\n"
              "Phase 2: The gripper should move to the object.\nThat is all.")
    assert parse_phases(answer) == {1: "move above the object; be open", 2: "move to the object"}


def test_a_family_file_of_ones_own_is_found_beside_the_task_file(tmp_path):
    """A new robot: its family file (the expert prompt parts) lives with the user's task file."""
    from torchrl_rlingua.llm.tasks import FAMILIES_DIR

    family = (FAMILIES_DIR / "panda.toml").read_text().replace('name = "panda"', 'name = "my_arm"', 1)
    family = family.replace("The robot is a Franka Emika Panda", "The robot is MY-ARM-9000", 1)
    (tmp_path / "my_arm.toml").write_text(family)
    f = tmp_path / "reach.toml"
    f.write_text(textwrap.dedent('''
        task = "PandaReach"
        family = "my_arm.toml"
        inputs = ["gripper_position", "target_position"]
        [description]
        text = "Reach the target."
    '''))
    task = load_task("x", task_file=f)
    assert task.family.name == "my_arm" and task.family.path == tmp_path / "my_arm.toml"
    assert "MY-ARM-9000" in build_prompts(task).stage1
    f.write_text(f.read_text().replace("my_arm.toml", "absent.toml"))
    with pytest.raises(TaskFileError, match="absent.toml.*a family of your own is a path in the task file"):
        load_task("x", task_file=f)
