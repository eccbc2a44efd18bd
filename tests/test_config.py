"""The typed training config, its generated CLI, the presets, and one-line errors for bad settings."""
import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from torchrl_rlingua.cli import main as cli_main
from torchrl_rlingua.train import ConfigError, TrainConfig, resolve
from torchrl_rlingua.train.config import config_parser, field_docs, overrides_from_namespace
from torchrl_rlingua.train.presets import preset_table

ROOT = Path(__file__).resolve().parents[1]


def parse(*flags):
    return overrides_from_namespace(config_parser().parse_args(list(flags)))


def test_every_field_has_a_docstring_and_a_flag():
    docs = field_docs()
    help_text = config_parser().format_help()
    for f in dataclasses.fields(TrainConfig):
        assert len(docs.get(f.name, "")) > 10, f"TrainConfig.{f.name} has no docstring"
        assert "--" + f.name.replace("_", "-") in help_text


def test_the_flags_of_the_old_train_script_keep_working():
    flags = parse("--task", "PandaPush", "--total-steps", "100", "--seed", "3", "--controller", "c.py",
                  "--eval-interval", "50", "--eval-episodes", "2", "--threads", "1", "--no-progress", "--out", "o",
                  "--no-controller", "--hidden", "64", "32", "--lambda-label", "5", "--mix-episodes", "--resume")
    assert flags == {"task": "PandaPush", "total_steps": 100, "seed": 3, "controller": "c.py", "eval_interval": 50,
                     "eval_episodes": 2, "threads": 1, "progress": False, "out": "o", "method": "td3",
                     "hidden": [64, 32], "lambda_label": 5.0, "mix_episodes": True, "resume": True}
    assert parse("--eval-average", "none") == {"eval_average": None}
    assert parse("--total-steps", "1e4") == {"total_steps": 10_000}


def test_best_is_the_default_and_paper_gives_the_papers_settings():
    best = resolve({"task": "PandaPush"}).config
    assert (best.lambda_label, best.total_steps, best.gamma, best.lambda_annl) == (5.0, 40_000, 0.975, 0.99995)
    paper = resolve({"task": "PandaPush", "preset": "paper"}).config
    assert (paper.lambda_label, paper.gamma, paper.p_llm, paper.lambda_im) == (0.0, 0.975, 0.25, 1.0)
    stack = resolve({"task": "PandaStack"}).config
    assert (stack.warmup_steps, stack.mix_episodes, stack.lambda_im, stack.actor_hidden) == (50_000, True, 50.0,
                                                                                             [512, 512, 512])
    rlbench = resolve({"task": "open_drawer", "preset": "paper"}).config
    assert (rlbench.gamma, rlbench.lambda_annl) == (0.96, 0.999999)  # the family's, not a name prefix


def test_flags_override_the_preset_and_the_sources_are_recorded():
    resolved = resolve({"task": "PandaSlide", "lambda_label": 1.0, "actor_hidden": None})
    assert resolved.config.lambda_label == 1.0 and resolved.config.actor_hidden is None
    assert resolved.config.eval_average == 0.001  # the rest of the preset stays
    assert [s["section"] for s in resolved.sources] == ["panda", "PandaSlide"]
    assert all(s["about"] for s in resolved.sources)


def test_every_best_entry_names_results_and_sets_only_real_fields():
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    best = preset_table("best")
    families = best.pop("family")
    for task, section in best.items():
        assert section["about"] and section["results"], task
        assert set(section) - {"about", "results"} <= fields, task
        resolve({"task": task})  # valid
    for family, section in families.items():
        assert section["about"] and section["results"], family
        assert set(section) - {"about", "results"} <= fields, family
    for name, section in [*best.items(), *families.items()]:
        for folder in section["results"]:
            assert (ROOT / folder).is_dir(), (name, folder)


def test_a_family_recipe_applies_to_each_task_of_the_family_under_the_tasks_own():
    resolved = resolve({"task": "close_jar"})
    assert [s["section"] for s in resolved.sources] == ["rlbench", "family.rlbench"]
    assert resolved.config.lambda_label == 5.0 and resolved.config.actor_hidden == [512, 512, 512]
    assert resolve({"task": "close_jar", "preset": "paper"}).config.lambda_label == 0.0
    assert resolve({"task": "PandaPush"}).config.actor_hidden is None  # another family's tasks: untouched


def test_the_python_api_gets_the_same_one_line_errors_and_types():
    with pytest.raises(ConfigError, match="'total_stepz' is not a setting"):
        resolve({"task": "PandaReach", "total_stepz": 5})
    with pytest.raises(ConfigError, match="--total-steps must be a whole number, got 'x'"):
        resolve({"task": "PandaReach", "total_steps": "x"})
    config = resolve({"task": "PandaReach", "total_steps": "2000", "q_target_range": [0, 1], "lr": 1}).config
    assert (config.total_steps, config.q_target_range, config.lr) == (2000, [0.0, 1.0], 1.0)
    assert isinstance(config.lr, float)


def test_a_preset_file_of_ones_own(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text('[PandaPush]\nabout = "mine"\nlambda_im = 3.0\nbatch_size = 64\n')
    config = resolve({"task": "PandaPush", "preset": str(path)}).config
    assert (config.lambda_im, config.batch_size, config.lambda_label) == (3.0, 64, 0.0)  # on top of paper
    path.write_text("seed = 4\n")
    with pytest.raises(ConfigError, match="--seed, which a preset may not set"):
        resolve({"task": "PandaPush", "preset": str(path)})
    path.write_text("lambda_imm = 4\n")
    with pytest.raises(ConfigError, match="'lambda_imm', which is not a setting"):
        resolve({"task": "PandaPush", "preset": str(path)})
    # top-level keys hold for every task, the task's own section goes on top of them
    path.write_text('batch_size = 32\nlambda_im = 2.0\n[PandaPush]\nlambda_im = 3.0\n[PandaReach]\nbatch_size = 16\n')
    config = resolve({"task": "PandaPush", "preset": str(path)}).config
    assert (config.batch_size, config.lambda_im) == (32, 3.0)
    # a section that names no task, or a bad value in another task's section, is reported, never skipped
    path.write_text('[default]\nlambda_im = 3.0\n')
    with pytest.raises(ConfigError, match=r"has a section \[default\], which is not a registered task"):
        resolve({"task": "PandaPush", "preset": str(path)})
    path.write_text('[PandaPush]\nlambda_im = 3.0\n[PandaReach]\ntotal_steps = "x"\n')
    with pytest.raises(ConfigError, match=r"\[PandaReach\]: --total-steps must be a whole number"):
        resolve({"task": "PandaPush", "preset": str(path)})


@pytest.mark.parametrize("flags, message", [
    (["--task", "NoSuchTask"], "--task: unknown task 'NoSuchTask'"),
    (["--total-steps", "-5"], "--total-steps must be >= 1, got -5"),
    (["--p-llm", "1.5"], "--p-llm must be in [0, 1], got 1.5"),
    (["--gamma", "abc"], "--gamma must be a number, got 'abc'"),
    (["--preset", "fastest"], "--preset must be one of best, paper or a .toml file"),
    (["--controller-variant", "nope"], "--controller-variant: task 'PandaReach' has no controller variant 'nope'"),
    (["--async-collection"], "--async-collection needs --backend process --collectors 1"),
    (["--async-collection", "--backend", "process", "--collectors", "2"], "got --backend process --collectors 2"),
    (["--q-target-range", "1", "0"], "--q-target-range must be two values LO HI with LO < HI, got [1.0, 0.0]"),
    (["--q-target-range", "0"], "--q-target-range must be two values LO HI with LO < HI, got [0.0]"),
    (["--label-failures"], "--label-failures needs --lambda-label > 0"),
])
def test_bad_settings_are_one_line_errors_naming_the_flag(flags, message, tmp_path, capsys):
    assert cli_main(["train", *flags, "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rlingua train: error: ") and message in err and "\n" not in err
    assert "Traceback" not in err


def test_a_controller_that_fails_every_call_stops_the_run_with_one_line(tmp_path, capsys):
    path = tmp_path / "broken.py"
    path.write_text("import numpy as np\ndef controller(gripper_position):\n    return np.zeros(3)[7]\n")
    assert cli_main(["train", "--task", "PandaReach", "--controller", str(path), "--total-steps", "100",
                     "--out", str(tmp_path / "run"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("rlingua train: error: ") and "consecutive calls" in last and "IndexError" in last
    assert f"rlingua check {path} --task PandaReach" in last


def test_a_file_that_is_not_a_controller_is_named_not_quoted(tmp_path, capsys):
    secret = "sk-do-not-print-me-0123456789"
    for content in (f"api_key = '{secret}'\nimport os\n", f"{secret} not python at all\n"):
        path = tmp_path / "notes.py"
        path.write_text(content)
        assert cli_main(["train", "--controller", str(path), "--out", str(tmp_path / "run")]) == 2
        err = capsys.readouterr().err
        assert str(path) in err and "line" in err and secret not in err and len(err.strip().splitlines()) == 1
    assert cli_main(["train", "--controller", str(tmp_path / "absent.py"), "--out", str(tmp_path / "r")]) == 2
    assert "no such file" in capsys.readouterr().err


def test_a_binary_controller_file_is_one_line_and_a_byte_order_mark_is_fine(tmp_path, capsys):
    binary = tmp_path / "blob.py"
    binary.write_bytes(b"\xe8\x00\xff" + bytes(range(256)))
    for command in (["train", "--controller", str(binary), "--out", str(tmp_path / "run")],
                    ["controller", "PandaReach", "--controller", str(binary), "--episodes", "1"],
                    ["check", str(binary), "--task", "PandaReach"]):
        assert cli_main(command) == 2
        err = capsys.readouterr().err.strip()
        assert "Traceback" not in err and len(err.splitlines()) == 1, err
        assert f"{binary} is not a Python source file: not UTF-8 text (byte 0 is 0xe8)" in err
    from torchrl_rlingua.controllers import load_controller_file

    bom = tmp_path / "bom.py"
    bom.write_bytes(b"\xef\xbb\xbfimport numpy as np\ndef controller(gripper_position):\n    return np.zeros(3)\n")
    fn = load_controller_file(bom, task="PandaReach", isolation="inprocess")
    assert fn(gripper_position=np.zeros(3)).tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("body, kind", [("X = 1 / 0", "ZeroDivisionError"), ("X = [0] * 10**9", "SandboxResourceError"),
                                        ("X = 0\nwhile True:\n    X = X + 1", "ControllerTimeoutError")])
def test_a_controller_file_whose_module_body_fails_is_one_line(tmp_path, capsys, body, kind):
    path = tmp_path / "bad.py"
    path.write_text(f"import numpy as np\n{body}\ndef controller(gripper_position):\n    return np.zeros(3)\n")
    assert cli_main(["check", str(path), "--task", "PandaReach", "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    assert f"{path}: {kind}: while running the module body" in err and "(at line " in err


def test_rlingua_train_refuses_to_overwrite_a_run(tmp_path, capsys):
    (tmp_path / "checkpoint").mkdir()
    (tmp_path / "checkpoint" / "manifest.json").write_text("{}")
    assert cli_main(["train", "--out", str(tmp_path), "--total-steps", "10"]) == 2
    assert "already holds a run: pass --resume" in capsys.readouterr().err


def test_the_result_line_to_a_closed_reader_ends_quietly():
    """A sweep stopped with Ctrl-C closes the pipe its trainings print their summary to: no traceback."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)
    code = "from torchrl_rlingua.cli import _print_to_a_reader_that_may_be_gone as p; p('{}' * 50000); print('more')"
    out = subprocess.run([sys.executable, "-c", code], stdout=write_end, stderr=subprocess.PIPE, text=True, timeout=300)
    os.close(write_end)
    assert out.returncode == 0 and out.stderr == "", out.stderr[-500:]


def test_the_console_command_is_installed():
    out = subprocess.run([sys.executable, "-m", "torchrl_rlingua", "train", "--help"], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0 and "--lambda-label" in out.stdout and "--preset" in out.stdout


@pytest.mark.parametrize("argv, message", [
    (["controller", "PandaPush", "--variant", "nope"], "task 'PandaPush' has no controller variant 'nope'"),
    (["controller", "NoSuchTask"], "unknown task 'NoSuchTask'"),
    (["prompt", "NoSuchTask"], "no task file for 'NoSuchTask'"),
    (["check", "{tmp}/absent.py", "--task", "PandaReach"], "no such file or directory: {tmp}/absent.py"),
    (["check", "{tmp}/bad.py", "--task", "PandaReach"], "controller code refused: line 1"),
    (["synthesize", "NoSuchTask", "--out", "{tmp}/out", "--replay", "{tmp}"], "no task file for 'NoSuchTask'"),
])
def test_every_command_reports_a_users_mistake_in_one_line(argv, message, tmp_path, capsys):
    (tmp_path / "bad.py").write_text("def controller(gripper_position:\n")
    argv = [a.format(tmp=tmp_path) for a in argv]
    assert cli_main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"rlingua {argv[0]}: error: ") and message.format(tmp=tmp_path) in err
    assert "\n" not in err and "Traceback" not in err
