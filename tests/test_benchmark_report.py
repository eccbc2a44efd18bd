"""The benchmark report (``rlingua report``, ``torchrl_rlingua.results.report``): tables and figures of
experiments declared as files, on synthetic run folders."""
import pytest
from conftest import load_repo_script, write_experiment, write_run

from torchrl_rlingua.results.experiments import ExperimentError
from torchrl_rlingua.results.report import main, write_report


def table(root, task, experiment):
    """``{label: cells}`` of the first table of ``<task>/<experiment>.md``."""
    text = (root / "benchmarks" / "results" / task / f"{experiment}.md").read_text()
    first = text.split("| task | method |")[1].split("\n\n")[0]
    return {line.split(" | ")[1]: line.split(" | ") for line in first.splitlines() if line.startswith(f"| {task} |")}


def test_rows_give_steps_to_threshold_held_level_and_ratio_with_labels_from_the_files(tmp_path):
    write_experiment(tmp_path, "base", label="baseline")
    write_run(tmp_path, "PandaReach", "base", "td3-s0", [0.1, 0.5, 0.8, 0.9])      # 0.8 at 300
    write_run(tmp_path, "PandaReach", "base", "td3-s1", [0.1, 0.2, 0.3, 0.85])     # 0.8 at 400
    write_run(tmp_path, "PandaReach", "base", "rlingua-s0", [0.9, 0.9, 0.7, 0.9])  # 0.8 at 100, stays from 400
    write_run(tmp_path, "PandaReach", "base", "rlingua-s1", [0.5, 0.95, 1.0, 1.0])  # 0.8 at 200, stays from 200
    write_run(tmp_path, "PandaReach", "base", "controller-s0", [1.0])
    write_run(tmp_path, "PandaReach", "base", "controller-s1", [0.9])
    write_experiment(tmp_path, "ablation", label="the ablation", methods=["rlingua"], seeds=[0],
                     report={"compare": ["base"]})
    write_run(tmp_path, "PandaReach", "ablation", "rlingua-s0", [0.0, 0.0, 0.0, 0.2])
    write_report(tmp_path)
    rows = table(tmp_path, "PandaReach", "ablation")
    rlingua, td3, ablated = rows["baseline: RLingua"], rows["baseline: TD3 (+HER on goal tasks)"], rows["the ablation"]
    assert rlingua[2] == "150 [100, 200]" and td3[2] == "350 [300, 400]"
    assert rlingua[4] == "300 [200, 400]"  # stays >= 0.8 from
    assert rlingua[8] == f"{150 / 350:.2f}" and rlingua[9] == "2 |"
    assert ablated[2] == ">400" and ablated[5] == "0.20" and ablated[6] == "0.05"  # mean of the last evals
    assert rlingua[6] == f"{(0.85 + 0.8625) / 2:.2f}"  # median over seeds of the last-eval means
    assert rows["controller alone"][5] == "0.95"  # median of the controller seeds
    results = tmp_path / "benchmarks" / "results"
    assert (results / "PandaReach" / "ablation.png").exists() and (results / "PandaReach" / "base.png").exists()
    # The label is the experiment file's: change it and the table follows.
    write_experiment(tmp_path, "ablation", label="renamed", methods=["rlingua"], seeds=[0],
                     report={"compare": ["base"]})
    write_report(tmp_path, experiments=["ablation"], figures=False)
    assert "renamed" in table(tmp_path, "PandaReach", "ablation") and "the ablation" not in table(
        tmp_path, "PandaReach", "ablation")


def test_thresholds_choose_the_steps_to_columns_and_the_ratios_level(tmp_path):
    write_experiment(tmp_path, "e", seeds=[0], methods=["rlingua", "td3"], report={"thresholds": [0.6]})
    write_run(tmp_path, "PandaReach", "e", "td3-s0", [0.1, 0.3, 0.6, 0.7])      # 0.6 at 300, never 0.8
    write_run(tmp_path, "PandaReach", "e", "rlingua-s0", [0.2, 0.65, 0.7, 0.9])  # 0.6 at 200
    write_report(tmp_path, figures=False)
    lines = (tmp_path / "benchmarks" / "results" / "PandaReach" / "e.md").read_text().split("| task |")[1]
    header, separator = ("| task |" + lines).splitlines()[:2]
    assert "| steps to 0.6 | stays ≥ 0.6 from | final success" in header and "steps-to-0.6 ratio" in header
    assert separator.count("---") == len(header.split(" | "))  # the separator matches the header
    rlingua = table(tmp_path, "PandaReach", "e")["e label: RLingua"]
    assert rlingua[2] == "200 [200, 200]" and rlingua[4] == "0.90" and rlingua[7] == f"{200 / 300:.2f}"


def test_compare_draws_chosen_experiments_side_by_side_with_method_filters(tmp_path):
    write_experiment(tmp_path, "rerun", label="rerun", methods=["rlingua"], seeds=[0])
    write_experiment(tmp_path, "earlier", label="earlier", seeds=[0])
    write_run(tmp_path, "PandaReach", "rerun", "rlingua-s0", [0.5, 0.9])
    write_run(tmp_path, "PandaReach", "earlier", "rlingua-s0", [0.1, 0.2])
    write_run(tmp_path, "PandaReach", "earlier", "td3-s0", [0.1, 0.3])
    written = write_report(tmp_path, compare=["rerun", "earlier:td3"])
    results = tmp_path / "benchmarks" / "results"
    assert results / "PandaReach" / "rerun+earlier.png" in written
    rows = table(tmp_path, "PandaReach", "rerun+earlier")
    assert rows["rerun"][5] == "0.90" and rows["earlier: TD3 (+HER on goal tasks)"][5] == "0.30"
    assert "earlier: RLingua" not in rows  # filtered out
    with pytest.raises(ExperimentError, match="nope"):
        write_report(tmp_path, compare=["rerun", "nope"])


def test_free_success_policy_does_not_move_the_robot():
    import torch
    from torchrl_rlingua.envs import make_task_env

    script = load_repo_script("benchmarks/free_success.py")
    env = make_task_env("PandaPush", seed=0)
    traj = env.rollout(20, script.zero_action_policy(env))
    assert torch.equal(traj["action"], torch.zeros(20, 3))
    gripper = traj["next", "observation"][:, :3]
    assert (gripper - gripper[0]).abs().max() < 2e-3  # the arm holds still under the zero action


def test_never_reached_names_each_seeds_budget_when_they_differ(tmp_path):
    write_experiment(tmp_path, "e", methods=["td3"], seeds=[0, 1])
    write_run(tmp_path, "PandaReach", "e", "td3-s0", [0.1, 0.2])            # budget 200
    write_run(tmp_path, "PandaReach", "e", "td3-s1", [0.1, 0.2, 0.3, 0.4])  # budget 400
    write_report(tmp_path, figures=False)
    assert table(tmp_path, "PandaReach", "e")["e label"][2] == ">200–400"


def test_eval_average_runs_report_the_averaged_and_the_live_actor(tmp_path):
    write_experiment(tmp_path, "avg", label="labels, averaged", methods=["rlingua", "td3"], seeds=[0])
    write_run(tmp_path, "PandaReach", "avg", "rlingua-s0", [0.5, 0.9], live=[0.4, 0.6])
    write_run(tmp_path, "PandaReach", "avg", "td3-s0", [0.1, 0.2])
    write_report(tmp_path, figures=False)
    rows = table(tmp_path, "PandaReach", "avg")
    assert rows["labels, averaged: RLingua (averaged actor)"][5] == "0.90"
    live = rows["labels, averaged: RLingua (live actor)"]
    assert live[5] == "0.60" and live[8] == "–"  # neither reached 0.8; no ratio


def test_windows_give_each_seeds_mean_eval_over_a_stretch_of_steps(tmp_path):
    write_experiment(tmp_path, "e", methods=["rlingua", "controller"], seeds=[0, 1],
                     report={"windows": ["200-300", "350-400", "500-600"]})
    write_run(tmp_path, "PandaReach", "e", "rlingua-s0", [0.2, 0.4, 0.6, 0.8])  # steps 100..400
    write_run(tmp_path, "PandaReach", "e", "rlingua-s1", [0.0, 1.0, 0.5, 0.9])
    write_run(tmp_path, "PandaReach", "e", "controller-s0", [0.9])
    write_run(tmp_path, "PandaReach", "e", "controller-s1", [0.9])
    write_report(tmp_path, figures=False)
    text = (tmp_path / "benchmarks" / "results" / "PandaReach" / "e.md").read_text()
    window_table = text.split("per window of env steps")[1].split("\n\n")[1]
    rows = [line.split(" | ") for line in window_table.splitlines() if line.startswith("| PandaReach |")]
    assert len(rows) == 1  # the controller alone has no curve to average
    assert rows[0][2:5] == ["0.50/0.75", "0.80/0.90", "–/–"]


def test_a_malformed_window_is_refused_with_its_text(tmp_path, capsys):
    for bad in ("60000", "9-1"):
        with pytest.raises(SystemExit):
            main(["--root", str(tmp_path), "--windows", bad])
        assert repr(bad) in capsys.readouterr().err


def test_stopped_runs_are_labelled_and_left_out_with_finished_only(tmp_path):
    write_experiment(tmp_path, "e", methods=["rlingua"], seeds=[0, 1], budget=1000)
    write_run(tmp_path, "PandaReach", "e", "rlingua-s0", [0.2, 0.9], budget=200)
    write_run(tmp_path, "PandaReach", "e", "rlingua-s1", [0.1, 0.3], live=[0.0, 0.2], budget=1000, finished=False)
    write_report(tmp_path, figures=False)
    rows = table(tmp_path, "PandaReach", "e")
    averaged = rows["e label (averaged actor) (stopped)"]
    assert averaged[2] == ">200" and averaged[5] == "0.30"  # not within the steps it ran
    assert rows["e label (live actor) (stopped)"][5] == "0.20"
    write_report(tmp_path, figures=False, finished_only=True)
    assert list(table(tmp_path, "PandaReach", "e")) == ["e label"]


def test_report_wrapper_script_and_cli_regenerate_the_same_files(tmp_path, capsys):
    from torchrl_rlingua.cli import main as cli_main

    write_experiment(tmp_path, "e", methods=["rlingua"], seeds=[0])
    write_run(tmp_path, "PandaReach", "e", "rlingua-s0", [0.2, 0.9])
    assert cli_main(["report", "--root", str(tmp_path), "--no-figures"]) == 0
    first = (tmp_path / "benchmarks" / "results" / "summary.csv").read_text()
    assert load_repo_script("benchmarks/report.py").main(["--root", str(tmp_path), "--no-figures"]) == 0
    assert (tmp_path / "benchmarks" / "results" / "summary.csv").read_text() == first
    assert cli_main(["report", "--root", str(tmp_path), "--experiments", "nope"]) == 2
    assert "nope" in capsys.readouterr().err
    # a folder that is not a checkout (a typo, another directory): one line, and nothing is written there
    elsewhere = tmp_path / "elsewhere"
    assert cli_main(["report", "--root", str(elsewhere)]) == 2
    assert "has no benchmarks/experiments/ folder" in capsys.readouterr().err and not elsewhere.exists()


def test_each_tasks_figure_and_table_hold_only_that_tasks_runs(tmp_path):
    write_experiment(tmp_path, "two", tasks=["PandaReach", "PandaPush", "PandaSlide"], methods=["rlingua"], seeds=[0])
    write_run(tmp_path, "PandaReach", "two", "rlingua-s0", [0.9, 1.0, 1.0, 1.0])
    write_run(tmp_path, "PandaPush", "two", "rlingua-s0", [0.0, 0.1, 0.2, 0.3])
    write_report(tmp_path, figures=False)
    assert table(tmp_path, "PandaReach", "two")["two label"][5] == "1.00"
    assert table(tmp_path, "PandaPush", "two")["two label"][5] == "0.30"
    assert not (tmp_path / "benchmarks" / "results" / "PandaSlide" / "two.md").exists()  # no runs there yet


def test_docs_pages_show_the_presets_justifying_results_per_task_and_per_family(tmp_path):
    write_experiment(tmp_path, "push-40k-label5", tasks=["PandaPush"], methods=["rlingua"], seeds=[0])
    write_run(tmp_path, "PandaPush", "push-40k-label5", "rlingua-s0", [0.2, 0.7, 0.9, 0.95])
    write_experiment(tmp_path, "side", tasks=["PandaPush"], methods=["td3"], seeds=[0], label="a side study")
    write_run(tmp_path, "PandaPush", "side", "td3-s0", [0.0, 0.1, 0.1, 0.1])
    write_experiment(tmp_path, "rlbench-50k-label5-avg-actor512", tasks=["push_button", "close_jar"],
                     methods=["rlingua"], seeds=[0], report={"compare": ["rlbench-50k-label5-avg-actor512-s1"]})
    write_run(tmp_path, "push_button", "rlbench-50k-label5-avg-actor512", "rlingua-s0", [0.5, 1.0, 1.0, 1.0])
    write_experiment(tmp_path, "rlbench-50k-label5-avg-actor512-s1", tasks=["push_button"], methods=["rlingua"],
                     seeds=[1])
    write_run(tmp_path, "push_button", "rlbench-50k-label5-avg-actor512-s1", "rlingua-s1", [0.1, 0.2, 0.3, 0.4])
    write_report(tmp_path)
    docs = tmp_path / "docs" / "results"
    push = (docs / "PandaPush.md").read_text()
    assert "`best.toml [PandaPush]`" in push and "## push-40k-label5" in push
    assert "| PandaPush | push-40k-label5 label | 300 [300, 300] |" in push  # its table, copied in
    assert "| [side](../../benchmarks/results/PandaPush/side.md) | a side study |" in push  # the others, listed
    assert not (docs / "PandaReach.md").exists()  # no runs, no page
    family = (docs / "rlbench.md").read_text()
    assert "| push_button | rlingua | – | 0 | yes | 1.00 | 0.88 | 1.00 | 200 | 200 |" in family
    assert "| push_button | rlingua | `…-s1` | 1 | yes | 0.40 | 0.25 | 0.40 | – | – |" in family  # a compared one
    assert "| close_jar | – | – | – | not run yet |" in family
    assert (tmp_path / "benchmarks" / "results" / "rlbench-rlbench-50k-label5-avg-actor512.png").exists()


def test_a_curve_has_one_colour_on_every_panel_of_the_family_figure(tmp_path, monkeypatch):
    import torchrl_rlingua.results.report as report

    write_experiment(tmp_path, "rlbench-50k-label5-avg-actor512", tasks=["push_button", "close_jar"],
                     methods=["rlingua"], seeds=[0], report={"compare": ["rlbench-50k-label5-avg-actor512-s1"]})
    write_run(tmp_path, "push_button", "rlbench-50k-label5-avg-actor512", "rlingua-s0", [0.5, 1.0])
    write_experiment(tmp_path, "rlbench-50k-label5-avg-actor512-s1", tasks=["push_button", "close_jar"],
                     methods=["rlingua"], seeds=[1], label="seed one")
    write_run(tmp_path, "push_button", "rlbench-50k-label5-avg-actor512-s1", "rlingua-s1", [0.1, 0.4])
    write_run(tmp_path, "close_jar", "rlbench-50k-label5-avg-actor512-s1", "rlingua-s1", [0.2, 0.3])  # alone here
    drawn, real_draw = {}, report.draw

    def recording_draw(ax, title, series, **kwargs):
        real_draw(ax, title, series, **kwargs)
        drawn[title] = {line.get_label(): line.get_color() for line in ax.lines if not line.get_label().startswith("_")}

    monkeypatch.setattr(report, "draw", recording_draw)
    write_report(tmp_path)
    seed_one = {task: next(c for label, c in lines.items() if label.startswith("seed one"))
                for task, lines in drawn.items() if ":" not in task}  # the family figure's panels
    assert set(seed_one) == {"push_button", "close_jar"}
    assert seed_one["push_button"] == seed_one["close_jar"]  # the first curve of close_jar, the second of push_button
    first = next(c for label, c in drawn["push_button"].items() if not label.startswith("seed one"))
    assert first != seed_one["push_button"]


def test_held_out_failures_of_the_handed_over_weights_and_the_controller_are_tabled(tmp_path):
    import json

    write_experiment(tmp_path, "e", methods=["rlingua"], seeds=[0])
    run = write_run(tmp_path, "PandaReach", "e", "rlingua-s0", [0.2, 0.3], live=[0.5, 0.6])  # hands over the live actor

    def entry(success, off_table):
        failed = round(200 * (1 - success))
        return {"success": success, "episodes": 200,
                "failures": {"episodes": 200, "failed": failed,
                             "diagnostics": {"frac_off_table/object": off_table, "final_dist/object-target": 0.12,
                                             "final_dist/gripper-object": 0.3}}}

    (run / "heldout.json").write_text(json.dumps({"step": 200, "deployed": "live",
                                                  "heldout": {"live": entry(0.6, 0.1), "average": entry(0.3, 0.4)},
                                                  "controller": entry(0.35, 0.45)}))
    write_report(tmp_path, figures=False)
    text = (tmp_path / "benchmarks" / "results" / "PandaReach" / "e.md").read_text()
    held = [line for line in text.splitlines() if line.startswith("| e/rlingua-s0 | 200 |")]
    assert held == ["| e/rlingua-s0 | 200 | 0.600 | – | 0.300 | 0.350 | 200 |"]
    failures = [line for line in text.splitlines() if line.startswith("| e/rlingua-s0 | ")][1:]
    assert failures == ["| e/rlingua-s0 | live | 80 of 200 | off_table/object 0.10 | object-target 0.120 |",
                        "| e/rlingua-s0 | controller | 130 of 200 | off_table/object 0.45 | object-target 0.120 |"]


def test_a_run_handing_over_its_kept_weights_reports_them(tmp_path):
    import csv
    import json

    write_experiment(tmp_path, "e", methods=["rlingua"], seeds=[0])
    # The live actor's five evals to step 500 beat every final set's last five: the kept copy is handed over.
    run = write_run(tmp_path, "PandaReach", "e", "rlingua-s0", [0.1, 0.2, 0.3, 0.3, 0.3, 0.2, 0.2, 0.2, 0.2, 0.2],
                    live=[0.5, 0.9, 0.9, 0.9, 0.8, 0.1, 0.1, 0.1, 0.1, 0.1])
    summary = json.loads((run / "summary.json").read_text())
    kept = {"step": 500, "weights": "live", "score": 0.8, "success": 0.8}
    (run / "summary.json").write_text(json.dumps({**summary, "best": kept}))
    played = {name: {"success": s, "episodes": 200, "failures": {"episodes": 200, "failed": 0, "diagnostics": {}}}
              for name, s in (("live", 0.15), ("average", 0.25), ("best", 0.85))}
    (run / "heldout.json").write_text(json.dumps({"step": 1000, "deployed": "best", "heldout": played}))
    write_report(tmp_path, figures=False)
    row = next(csv.DictReader(open(tmp_path / "benchmarks" / "results" / "summary.csv")))
    assert row["actor"] == "best" and float(row["heldout_success"]) == 0.85 and float(row["final_success"]) == 0.8
    assert float(row["heldout_live_success"]) == 0.15
    text = (tmp_path / "benchmarks" / "results" / "PandaReach" / "e.md").read_text()
    assert "| e/rlingua-s0 | 1000 | 0.150 | – | 0.250 | 0.850 (live at 500) | – | 200 |" in text.splitlines()
