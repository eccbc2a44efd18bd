"""Declared experiments (torchrl_rlingua.results): experiment files, per-run metrics, summary.csv, the sweep,
and the migrated results in benchmarks/ (every command reproduces its run's config; no absolute paths)."""
import csv
import json
import shlex
import shutil
import tomllib
from pathlib import Path

import pytest
from conftest import ROOT, load_repo_script, write_experiment, write_run

from torchrl_rlingua.results import ExperimentError, experiment_runs, load_experiment, load_experiments, run_metrics
from torchrl_rlingua.results.report import COLUMNS, write_report
from torchrl_rlingua.results.runs import stays_above, steps_to, undeclared_runs

RESULTS = ROOT / "benchmarks" / "results"


def summary(root):
    with open(root / "benchmarks" / "results" / "summary.csv") as f:
        return list(csv.DictReader(f))


# -- metrics and summary.csv on synthetic runs ---------------------------------------------------------------


def test_steps_to_and_stays_above_read_the_curve():
    steps, values = [100, 200, 300, 400, 500], [0.5, 0.85, 0.7, 0.9, 0.95]
    assert steps_to(steps, values, 0.8) == 200 and steps_to(steps, values, 0.9) == 400
    assert stays_above(steps, values, 0.8) == 400  # dipped at 300
    assert stays_above(steps, values, 0.96) is None and steps_to(steps, values, 0.96) is None
    assert stays_above(steps, [0.9, 0.9, 0.1], 0.8) is None  # ends below


def test_run_metrics_on_a_synthetic_run(tmp_path):
    exp_path = write_experiment(tmp_path, "e", methods=["rlingua"], seeds=[3], budget=700)
    run = write_run(tmp_path, "PandaReach", "e", "rlingua-s3", [0.1, 0.5, 0.82, 0.6, 0.91, 0.95, 0.93], live=[0.0] * 7)
    (run / "run.json").write_text(json.dumps({"cpu": "Some CPU"}))
    (run / "heldout.json").write_text(json.dumps({"step": 700, "heldout": {"live": {"success": 0.7},
                                                                           "average": {"success": 0.88}}}))
    record, = experiment_runs(load_experiment(exp_path), tmp_path / "benchmarks" / "results")
    m = run_metrics(record)
    assert m["final_success"] == 0.93 and m["best_success"] == 0.95 and m["budget"] == 700
    assert m["last5_mean"] == pytest.approx((0.82 + 0.6 + 0.91 + 0.95 + 0.93) / 5)
    assert m["steps_to_0.8"] == 300 and m["steps_to_0.9"] == 500 and m["last_step"] == 700
    assert m["min_after_0.8"] == 0.6  # the dip after first touching 0.8
    assert m["heldout_success"] == 0.88 and m["actor"] == "average"  # the averaged actor's, as the curve's
    assert m["heldout_live_success"] == 0.7 and m["live_last5_mean"] == 0.0  # and the live actor's beside it
    assert m["steps_per_s"] == 12.5 and m["cpu"] == "Some CPU" and m["finished"] is True


def test_a_run_whose_live_actor_did_better_hands_it_over_and_reports_its_figures(tmp_path):
    exp_path = write_experiment(tmp_path, "e", methods=["rlingua"], seeds=[0], budget=600)
    average, live = [0.1, 0.2, 0.2, 0.3, 0.2, 0.3], [0.0, 0.1, 0.6, 0.9, 0.5, 0.8]
    run = write_run(tmp_path, "PandaReach", "e", "rlingua-s0", average, live=live)
    (run / "heldout.json").write_text(json.dumps({"step": 600, "heldout": {"live": {"success": 0.83},
                                                                           "average": {"success": 0.27}}}))
    record, = experiment_runs(load_experiment(exp_path), tmp_path / "benchmarks" / "results")
    m = run_metrics(record)
    assert record.deployed == m["actor"] == "live"
    assert m["heldout_success"] == 0.83 and m["final_success"] == 0.8 and m["best_success"] == 0.9
    assert m["last5_mean"] == pytest.approx(sum(live[-5:]) / 5) == m["live_last5_mean"]
    assert m["steps_to_0.8"] == 400


def test_a_run_whose_target_actor_did_best_hands_it_over_and_reports_its_figures(tmp_path):
    exp_path = write_experiment(tmp_path, "e", methods=["rlingua"], seeds=[0], budget=600)
    live, target = [0.1, 0.5, 0.9, 0.7, 0.6, 0.8], [0.0, 0.4, 0.8, 0.9, 0.9, 0.9]
    run = write_run(tmp_path, "PandaReach", "e", "rlingua-s0", live, target=target)
    (run / "heldout.json").write_text(json.dumps({"step": 600, "heldout": {"live": {"success": 0.81},
                                                                           "target": {"success": 0.915}}}))
    record, = experiment_runs(load_experiment(exp_path), tmp_path / "benchmarks" / "results")
    m = run_metrics(record)
    assert record.deployed == m["actor"] == "target"
    assert m["heldout_success"] == 0.915 == m["heldout_target_success"] and m["heldout_live_success"] == 0.81
    assert m["final_success"] == 0.9 and m["steps_to_0.9"] == 400 and m["min_after_0.8"] == 0.8  # the target's curve
    assert record.curve("success")[1] == live  # the live actor's curve stays readable


def test_summary_csv_has_the_columns_and_a_row_per_run(tmp_path):
    write_experiment(tmp_path, "a", seeds=[0, 1])
    for seed in (0, 1):
        write_run(tmp_path, "PandaReach", "a", f"rlingua-s{seed}", [0.5, 0.9])
        write_run(tmp_path, "PandaReach", "a", f"td3-s{seed}", [0.1, 0.2])
    write_run(tmp_path, "PandaReach", "a", "controller-s0", [0.96])
    write_run(tmp_path, "PandaReach", "a", "controller-s1", [0.9])
    write_experiment(tmp_path, "b", methods=["rlingua"], seeds=[1], report={"compare": ["a"]})
    write_run(tmp_path, "PandaReach", "b", "rlingua-s1", [0.3, 0.4, 0.5], finished=False, budget=1000)
    write_report(tmp_path, figures=False)
    with open(tmp_path / "benchmarks" / "results" / "summary.csv") as f:
        assert next(csv.reader(f)) == COLUMNS
    rows = summary(tmp_path)
    assert len(rows) == 7
    by = {(r["experiment"], r["method"], r["seed"]): r for r in rows}
    assert by[("a", "rlingua", "0")]["controller_success"] == "0.96"  # the same seed's controller run
    assert by[("a", "rlingua", "1")]["steps_to_0.9"] == "200" and by[("a", "td3", "1")]["steps_to_0.8"] == ""
    stopped = by[("b", "rlingua", "1")]
    assert stopped["finished"] == "false" and stopped["last_step"] == "300" and stopped["budget"] == "1000"
    assert stopped["controller_success"] == "0.9"  # from the compared experiment, same seed
    assert stopped["final_success"] == "0.5" and stopped["last5_mean"] == "0.4"
    assert by[("a", "controller", "1")]["final_success"] == "0.9"
    index = (tmp_path / "benchmarks" / "results" / "INDEX.md").read_text()
    assert "[a](../experiments/a.toml)" in index and "a label (6 runs)" in index
    assert "b label (1 run, 1 stopped)" in index



def test_above_controller_from_is_where_the_curve_stays_strictly_above_the_controller(tmp_path):
    write_experiment(tmp_path, "a", methods=["rlingua", "td3", "controller"], seeds=[0])
    write_run(tmp_path, "PandaReach", "a", "rlingua-s0", [0.1, 0.5, 0.4, 0.6, 0.7])  # evals at 100..500
    write_run(tmp_path, "PandaReach", "a", "td3-s0", [0.1, 0.3, 0.2, 0.4, 0.4])
    write_run(tmp_path, "PandaReach", "a", "controller-s0", [0.4])
    write_report(tmp_path, figures=False)
    by = {r["method"]: r for r in summary(tmp_path)}
    assert by["rlingua"]["above_controller_from"] == "400"  # 0.4 at 300 equals the controller: not above
    assert by["td3"]["above_controller_from"] == ""  # ends at the controller's level
    assert by["controller"]["above_controller_from"] == ""
    # budget 500: from 100 steps on; the worst eval is rlingua's 0.1 at 100 (0.1 - 0.4), td3's the same
    assert float(by["rlingua"]["min_margin_after_20pct"]) == pytest.approx(-0.3)
    assert by["controller"]["min_margin_after_20pct"] == ""


def test_min_margin_counts_only_the_evals_from_a_fifth_of_the_budget_on(tmp_path):
    curve = [0.0, 0.3, 0.45, 0.38, 0.6]  # evals at 100..500, the controller 0.4
    for name, budget in (("b500", 500), ("b1000", 1000), ("b2000", 2000)):
        write_experiment(tmp_path, name, methods=["rlingua", "controller"], seeds=[0])
        write_run(tmp_path, "PandaReach", name, "rlingua-s0", curve, budget=budget)
        write_run(tmp_path, "PandaReach", name, "controller-s0", [0.4])
    write_report(tmp_path, figures=False)
    margin = {r["experiment"]: float(r["min_margin_after_20pct"]) for r in summary(tmp_path) if r["method"] == "rlingua"}
    assert margin["b500"] == pytest.approx(-0.4)  # from 100 on: the 0.0 counts
    assert margin["b1000"] == pytest.approx(-0.1)  # from 200 on
    assert margin["b2000"] == pytest.approx(-0.02)  # from 400 on: 0.38


def test_a_runs_controller_figure_is_its_own_controllers(tmp_path):
    """The trainer's own start-of-run measurement first; a fallback never borrows another controller's runs."""
    from torchrl_rlingua.results.report import series_of

    write_experiment(tmp_path, "polished", seeds=[0])
    write_run(tmp_path, "PandaReach", "polished", "controller-s0", [0.96])
    write_run(tmp_path, "PandaReach", "polished", "rlingua-s0", [0.5, 0.9])
    write_experiment(tmp_path, "variant", methods=["rlingua"], seeds=[0], controller_variant="xy-swapped",
                     report={"compare": ["polished"]})
    write_run(tmp_path, "PandaReach", "variant", "rlingua-s0", [0.1, 0.3])  # recorded no measurement
    write_experiment(tmp_path, "measured", methods=["rlingua"], seeds=[0, 1], controller_variant="xy-swapped",
                     report={"compare": ["polished"]})
    write_run(tmp_path, "PandaReach", "measured", "rlingua-s0", [0.1, 0.3], controller_success=0.2)
    write_run(tmp_path, "PandaReach", "measured", "rlingua-s1", [0.1, 0.4], controller_success=0.3, finished=False)
    write_report(tmp_path, figures=False)
    by = {(r["experiment"], r["method"], r["seed"]): r for r in summary(tmp_path)}
    assert by[("polished", "rlingua", "0")]["controller_success"] == "0.96"
    assert by[("variant", "rlingua", "0")]["controller_success"] == ""  # not the polished controller's 0.96
    assert by[("measured", "rlingua", "0")]["controller_success"] == "0.2"
    assert by[("measured", "rlingua", "1")]["controller_success"] == "0.3"  # a stopped run's, from progress.json
    assert by[("measured", "rlingua", "1")]["above_controller_from"] == "200"
    experiments = load_experiments(tmp_path / "benchmarks" / "experiments")
    records = {name: experiment_runs(e, tmp_path / "benchmarks" / "results") for name, e in experiments.items()}
    parts = [(experiments["measured"], None), (experiments["polished"], None)]
    lines = [s for s in series_of(parts, records, "PandaReach") if s.controller]
    assert len(lines) == 1 and lines[0].experiment == "measured"
    assert sorted(v[1][0] for v in lines[0].curves.values()) == [0.2, 0.3]


# -- experiment files ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("keys, where", [
    ({"methods": ["rlingua", "sac"]}, "methods"),
    ({"tasks": ["NoSuchTask"]}, "tasks"),
    ({"budget": {"PandaPush": 100}}, "budget"),
    ({"budget": 0}, "budget"),
    ({"seeds": {"rlingua": [0]}}, "seeds"),
    ({"seeds": [0, 0]}, "seeds"),
    ({"overrides": {"lambda_labl": 5}}, "overrides.lambda_labl"),
    ({"overrides": {"seed": 1}}, "overrides.seed"),
    ({"overrides": {"gamma": "high"}}, "overrides.gamma"),
    ({"colour": "red"}, "colour"),
    ({"report": {"windows": ["9-1"]}}, "report.windows"),
    ({"report": {"compare": ["x:sac"]}}, "report.compare"),
    ({"preset": "missing.toml"}, "preset"),
])
def test_a_bad_experiment_file_is_a_one_line_error_naming_the_file_and_key(tmp_path, keys, where):
    path = write_experiment(tmp_path, "bad", **keys)
    with pytest.raises(ExperimentError) as err:
        load_experiment(path, tmp_path)
    message = str(err.value)
    assert message.startswith(f"{path}: {where}: ") and "\n" not in message


def test_a_missing_key_and_an_unknown_comparison_are_named(tmp_path):
    path = write_experiment(tmp_path, "e")
    path.write_text(path.read_text().replace('label = "e label"\n', ""))
    with pytest.raises(ExperimentError, match=r"e\.toml: label: missing"):
        load_experiment(path, tmp_path)
    write_experiment(tmp_path, "e", report={"compare": ["ghost"]})
    with pytest.raises(ExperimentError, match=r"e\.toml: report\.compare: no experiment 'ghost'"):
        load_experiments(tmp_path / "benchmarks" / "experiments", tmp_path)


def test_the_experiment_gives_each_run_its_train_flags(tmp_path):
    from torchrl_rlingua.train import resolve
    from torchrl_rlingua.train.config import config_parser, overrides_from_namespace

    exp = load_experiment(write_experiment(
        tmp_path, "e", tasks=["PandaReach", "PandaPush"], budget={"PandaReach": 300, "PandaPush": 2000},
        seeds={"rlingua": [0, 1], "td3": [2], "controller": [0]},
        overrides={"lambda_label": 5, "mix_episodes": True, "actor_hidden": [64, 64], "obs_norm": False}), tmp_path)
    assert ("PandaPush", "td3", 2) in exp.runs() and ("PandaPush", "td3", 0) not in exp.runs() and len(exp.runs()) == 8
    cfg = resolve(overrides_from_namespace(config_parser().parse_args(exp.train_flags("PandaPush", "td3", 2)))).config
    assert (cfg.task, cfg.method, cfg.seed, cfg.total_steps, cfg.eval_interval) == ("PandaPush", "td3", 2, 2000, 100)
    assert cfg.lambda_label == 5 and cfg.mix_episodes and cfg.actor_hidden == [64, 64] and not cfg.obs_norm
    assert cfg.gamma == 0.975 and cfg.preset == "paper"  # the paper preset of the panda family


# -- the sweep ------------------------------------------------------------------------------------------------


def test_sweep_stops_resumes_and_records_each_invocation(tmp_path):
    """Two invocations of the trainer (100 + 100 steps of PandaReach) and the controller alone."""
    path = write_experiment(tmp_path, "tiny", methods=["rlingua", "controller"], seeds=[0], budget=200,
                            eval_interval=100, eval_episodes=1,
                            overrides={"learning_starts": 50, "batch_size": 16, "hidden": [32, 32]})
    sweep = load_repo_script("benchmarks/sweep.py")
    results = tmp_path / "results"
    assert sweep.main([str(path), "--results", str(results), "--stop-after", "100", "--jobs", "1", "--heldout", "2"]) == 0
    run = results / "PandaReach" / "tiny" / "rlingua-s0"
    assert json.loads((run / "heldout.json").read_text())["step"] == 100  # a stopped run's last checkpoint
    assert not (run / "summary.json").exists() and (run / "checkpoint" / "manifest.json").exists()
    assert json.loads((results / "PandaReach" / "tiny" / "controller-s0" / "summary.json").read_text())[
        "final_success"] == 1.0
    assert sweep.main([str(path), "--results", str(results), "--jobs", "1", "--stop-at", "100"]) == 0  # there already
    assert not (run / "summary.json").exists()
    assert sweep.main([str(path), "--results", str(results), "--jobs", "1", "--heldout", "2"]) == 0  # resumes, finishes
    assert json.loads((run / "summary.json").read_text())["frames"] == 200
    held = json.loads((run / "heldout.json").read_text())
    assert held["step"] == 200 and held["heldout"]["live"]["episodes"] == 2
    assert [e["step"] for e in held["earlier"]] == [100]  # the first measurement is kept
    first, at, second = [shlex.split(line) for line in (run / "command.txt").read_text().splitlines()]
    assert first[:2] == ["rlingua", "train"] and "--resume" not in first and second[-1] == "--resume"
    assert at[at.index("--stop-at") + 1] == "100" and at[-1] == "--resume"
    assert first[first.index("--stop-after") + 1] == "100" and "--preset" in first
    with open(run / "eval.csv") as f:
        assert [r["step"] for r in csv.DictReader(f)] == ["0", "100", "200"]
    assert sweep.main([str(path), "--results", str(results), "--seeds", "7"]) == 2  # not declared


# -- the migrated results ---------------------------------------------------------------------------------------


def migration():
    return load_repo_script("tools/migrate_results.py")


def test_every_migrated_command_reproduces_its_runs_config_and_the_check_can_fail(tmp_path):
    tool = migration()
    result = tool.migrate(ROOT, check_only=True, log=lambda *_: None)  # raises on any mismatch
    assert result["runs"] >= 165 and result["trained"] >= 131 and result["moved"] == 0
    # The check fails on a command that trains something else than its config.json says.
    run = next(RESULTS.glob("PandaPush/push-40k-label5/rlingua-s0"))
    config = json.loads((run / "config.json").read_text())
    line = (run / "command.txt").read_text().splitlines()[0]
    assert tool.mismatches(tool.resolve_line(line), config) == []
    wrong = tool.mismatches(tool.resolve_line(line.replace("--lambda-label 5", "--lambda-label 1")), config)
    assert wrong == ["lambda_label: command gives 1.0, config.json has 5.0"]
    assert tool.mismatches(tool.resolve_line(line), {**config, "gamma": 0.99}) == [
        "gamma: command gives 0.975, config.json has 0.99"]
    assert tool.mismatches(tool.resolve_line(line), {**config, "new_knob": 1}) == [
        "new_knob: config.json has 1, and rlingua train has no such setting"]


def test_the_old_command_line_becomes_todays_without_resume():
    tool = migration()
    old = ("/work/main/examples/train_rlingua.py --task PandaSlide --seed 2 --total-steps 200000 --out "
           "benchmarks/results_slide/PandaSlide/rlingua-label5-avg-s2 --no-progress --threads 1 --lambda-label 5 "
           "--stop-after 60000 --resume")
    new, = tool.new_command_lines([old], "benchmarks/results/PandaSlide/x/rlingua-s2", stopped_at=120000)
    assert new == ("python -m torchrl_rlingua train --preset paper --task PandaSlide --seed 2 --total-steps 200000 "
                   "--out benchmarks/results/PandaSlide/x/rlingua-s2 --no-progress --threads 1 --lambda-label 5 "
                   "--stop-after 120000")
    finished, = tool.new_command_lines([old], "o", stopped_at=None)
    assert "--stop-after" not in finished and "--resume" not in finished


def test_no_recorded_command_holds_an_absolute_path():
    commands = sorted(RESULTS.rglob("command.txt"))
    assert len(commands) >= 165
    for path in commands:
        for line in path.read_text().splitlines():
            assert not any(tok.startswith("/") or "/work/" in tok for tok in shlex.split(line)), f"{path}: {line}"


def test_every_result_folder_a_preset_cites_exists():
    presets = sorted((ROOT / "torchrl_rlingua" / "train" / "presets").glob("*.toml"))
    cited = [p for preset in presets for section in tomllib.loads(preset.read_text()).values()
             for p in section.get("results", [])]
    assert len(cited) >= 10
    for path in cited:
        assert (ROOT / path).is_dir(), f"{path} (cited by a preset) does not exist"
        assert load_experiment(ROOT / "benchmarks" / "experiments" / f"{Path(path).name}.toml", ROOT)


def test_every_run_folder_belongs_to_an_experiment_that_declares_it():
    experiments = load_experiments(ROOT / "benchmarks" / "experiments", ROOT)
    assert len(experiments) >= 48
    names = {p.name for task in RESULTS.iterdir() if task.is_dir() for p in task.iterdir() if p.is_dir()}
    assert names <= set(experiments), f"result folders of no experiment: {sorted(names - set(experiments))}"
    for exp in experiments.values():
        assert not undeclared_runs(exp, RESULTS), exp.name
    assert not list((ROOT / "benchmarks").glob("results_*")), "an old result folder is left"
    rows = summary(ROOT)
    assert len(rows) == sum(len(experiment_runs(e, RESULTS)) for e in experiments.values())


def test_a_run_copied_again_with_its_final_files_gets_its_command_updated(tmp_path):
    """The re-run of the migration on a run that was still training when migrated (no training here)."""
    tool = migration()
    migrated = RESULTS / "push_button" / "rlbench-50k-label5-avg-actor512" / "rlingua-s0"
    dest = tmp_path / "benchmarks" / "results" / "push_button" / "x" / "rlingua-s0"
    dest.parent.mkdir(parents=True)
    shutil.copytree(migrated, dest)
    for finished in ("summary.json", "eval.csv"):  # as it was when migrated: stopped at its 10 000-step checkpoint
        (dest / finished).unlink(missing_ok=True)
    progress = json.loads((dest / "progress.json").read_text())
    progress["evals"] = [e for e in progress["evals"] if e["step"] <= 10_000]
    (dest / "progress.json").write_text(json.dumps(progress))
    assert tool.migrate_command(tmp_path, dest) is True  # the --out of its new home
    assert "--stop-after" in (dest / "command.txt").read_text() and tool.check_run(dest) == []
    src = tmp_path / "benchmarks" / "results_rlbench" / "push_button" / "rlingua-label5-avg-actor512-s0"
    src.mkdir(parents=True)
    progress = json.loads((dest / "progress.json").read_text())
    progress["evals"].append({**progress["evals"][-1], "step": 50000})
    (src / "progress.json").write_text(json.dumps(progress))
    (src / "summary.json").write_text(json.dumps({"final_success": 1.0, "finished": True}))
    assert tool.move(tmp_path, src, dest, use_git=False) == "updated from a newer copy" and not src.exists()
    assert tool.migrate_command(tmp_path, dest) is True and tool.migrate_command(tmp_path, dest) is False
    line, = (dest / "command.txt").read_text().splitlines()
    assert "--stop-after" not in line and line.endswith("--actor-hidden 512 512 512") and tool.check_run(dest) == []
    assert (dest / "command.old.txt").read_text() == (migrated / "command.old.txt").read_text()
