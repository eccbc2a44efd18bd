"""benchmarks/report.py: table rows from per-run eval.csv folders (synthetic curves)."""
import json
from pathlib import Path

import pytest
from conftest import load_repo_script


def load_report():
    return load_repo_script("benchmarks/report.py")


def write_run(folder: Path, successes: list[float], step: int = 100) -> None:
    folder.mkdir(parents=True)
    rows = ["step,success,return,wall_time,p"] + [f"{(i + 1) * step},{s},-1.0,0.0,0.1" for i, s in enumerate(successes)]
    (folder / "eval.csv").write_text("\n".join(rows) + "\n")
    (folder / "summary.json").write_text(json.dumps({"final_success": successes[-1]}))
    (folder / "command.txt").write_text(f"examples/train_rlingua.py --out {folder}\n")


def test_rows_merge_folders_and_give_steps_to_threshold_and_ratio(tmp_path):
    base, ablation = tmp_path / "base", tmp_path / "ablation"
    write_run(base / "T" / "td3-s0", [0.1, 0.5, 0.8, 0.9])      # 0.8 at 300
    write_run(base / "T" / "td3-s1", [0.1, 0.2, 0.3, 0.85])     # 0.8 at 400
    write_run(base / "T" / "rlingua-s0", [0.9, 0.9, 0.9, 0.9])  # 0.8 at 100
    write_run(base / "T" / "rlingua-s1", [0.5, 0.95, 1.0, 1.0])  # 0.8 at 200
    write_run(ablation / "T" / "rlingua-x-s0", [0.0, 0.0, 0.0, 0.2])
    (base / "T" / "rlingua-s2").mkdir()  # unfinished run: no summary.json, left out
    report = load_report()
    report.main(["--results", str(ablation), "--also", str(base)])
    table = (ablation / "results.md").read_text()
    rows = {line.split(" | ")[1]: line.split(" | ") for line in table.splitlines() if line.startswith("| T |")}
    rlingua, td3, ablated = rows[report.LABELS["rlingua"]], rows[report.LABELS["td3"]], rows["rlingua-x"]
    assert rlingua[2] == "150 [100, 200]" and td3[2] == "350 [300, 400]"
    assert rlingua[7] == f"{150 / 350:.2f}" and rlingua[8] == "2 |"
    assert ablated[2] == ">400" and ablated[4] == "0.20" and ablated[5] == "0.05"  # mean of the last evals
    assert rlingua[5] == f"{(0.9 + 0.8625) / 2:.2f}"  # median over seeds of the last-eval means
    assert (ablation / "T.png").exists() and not (base / "T.png").exists()


def test_thresholds_choose_the_steps_to_columns_and_the_ratios_level(tmp_path):
    write_run(tmp_path / "T" / "td3-s0", [0.1, 0.3, 0.6, 0.7])      # 0.6 at 300, never 0.8
    write_run(tmp_path / "T" / "rlingua-s0", [0.2, 0.65, 0.7, 0.9])  # 0.6 at 200
    report = load_report()
    report.main(["--results", str(tmp_path), "--thresholds", "0.6"])
    lines = (tmp_path / "results.md").read_text().splitlines()
    assert "| steps to 0.6 | final success" in lines[0] and "steps-to-0.6 ratio" in lines[0]
    assert lines[1].count("---") == len(lines[0].split(" | "))  # the separator matches the header
    rlingua = next(line for line in lines if line.startswith(f"| T | {report.LABELS['rlingua']} |")).split(" | ")
    assert rlingua[2] == "200 [200, 200]" and rlingua[3] == "0.90" and rlingua[6] == f"{200 / 300:.2f}"


def test_a_seed_in_two_folders_is_refused(tmp_path):
    write_run(tmp_path / "a" / "T" / "td3-s0", [0.1])
    write_run(tmp_path / "b" / "T" / "td3-s0", [0.2])
    with pytest.raises(ValueError, match="td3 seed 0"):
        load_report().main(["--results", str(tmp_path / "a"), "--also", str(tmp_path / "b")])


def test_also_methods_takes_only_the_named_baselines(tmp_path):
    rerun, earlier = tmp_path / "rerun", tmp_path / "earlier"
    write_run(rerun / "T" / "rlingua-s0", [0.5, 0.9])
    write_run(earlier / "T" / "rlingua-s0", [0.1, 0.2])  # superseded by the rerun: not a duplicate here
    write_run(earlier / "T" / "td3-s0", [0.1, 0.3])
    report = load_report()
    report.main(["--results", str(rerun), "--also", str(earlier), "--also-methods", "td3"])
    table = (rerun / "results.md").read_text()
    rows = {line.split(" | ")[1]: line.split(" | ") for line in table.splitlines() if line.startswith("| T |")}
    assert rows[report.LABELS["rlingua"]][4] == "0.90" and rows[report.LABELS["td3"]][4] == "0.30"
    assert table.count("examples/train_rlingua.py") == 2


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
    write_run(tmp_path / "T" / "td3-s0", [0.1, 0.2])            # budget 200
    write_run(tmp_path / "T" / "td3-s1", [0.1, 0.2, 0.3, 0.4])  # budget 400
    load_report().main(["--results", str(tmp_path)])
    row = next(line for line in (tmp_path / "results.md").read_text().splitlines() if line.startswith("| T |"))
    assert row.split(" | ")[2] == ">200–400"



def test_eval_average_runs_report_the_averaged_and_the_live_actor(tmp_path):
    run = tmp_path / "T" / "rlingua-label5-avg-s0"
    write_run(run, [0.5, 0.9])
    (run / "eval.csv").write_text("step,success,return,wall_time,p,success_online\n"
                                  "100,0.5,-1.0,0.0,0.1,0.4\n200,0.9,-1.0,0.0,0.1,0.6\n")
    report = load_report()
    report.main(["--results", str(tmp_path)])
    rows = {line.split(" | ")[1]: line.split(" | ") for line in (tmp_path / "results.md").read_text().splitlines()
            if line.startswith("| T |")}
    assert rows[report.LABELS["rlingua-label5-avg"]][4] == "0.90"
    live = rows[report.LABELS["rlingua-label5-avg" + report.LIVE_ACTOR]]
    assert live[4] == "0.60" and "RATIO" not in live[7] and "live actor" not in live[7]


def test_sweep_leaves_a_stopped_run_unfinished(tmp_path):
    sweep = load_repo_script("benchmarks/sweep.py")
    out = tmp_path / "PandaReach" / "rlingua-s0"
    args = ["--eval-interval", "100", "--eval-episodes", "1", "--learning-starts", "50", "--batch-size", "16",
            "--hidden", "32", "32"]
    message = sweep.run_training("PandaReach", "rlingua", 0, 200, out, args + ["--stop-after", "100"])
    assert message.endswith("stopped at 100 steps") and not (out / "summary.json").exists()
    message = sweep.run_training("PandaReach", "rlingua", 0, 200, out, args)  # resumes and finishes
    assert "success" in message and json.loads((out / "summary.json").read_text())["frames"] == 200


def test_windows_give_each_seeds_mean_eval_over_a_stretch_of_steps(tmp_path):
    write_run(tmp_path / "T" / "rlingua-s0", [0.2, 0.4, 0.6, 0.8])  # steps 100..400
    write_run(tmp_path / "T" / "rlingua-s1", [0.0, 1.0, 0.5, 0.9])
    write_run(tmp_path / "T" / "controller-s0", [0.9])
    report = load_report()
    report.main(["--results", str(tmp_path), "--windows", "200-300", "350-400", "500-600"])
    text = (tmp_path / "results.md").read_text()
    window_table = text.split("per window of env steps")[1]
    rows = [line.split(" | ") for line in window_table.splitlines() if line.startswith("| T |")]
    assert len(rows) == 1  # the controller alone has no curve to average
    assert rows[0][2:5] == ["0.50/0.75", "0.80/0.90", "–/–"]


def test_a_malformed_window_is_refused_with_its_text(tmp_path, capsys):
    write_run(tmp_path / "T" / "rlingua-s0", [0.2])
    for bad in ("60000", "9-1"):
        with pytest.raises(SystemExit):
            load_report().main(["--results", str(tmp_path), "--windows", bad])
        assert repr(bad) in capsys.readouterr().err


def test_stopped_runs_join_only_when_asked_from_their_last_checkpoint(tmp_path):
    write_run(tmp_path / "T" / "rlingua-s0", [0.2, 0.9])
    stopped = tmp_path / "T" / "rlingua-ep50-im5-actor512-s0"
    stopped.mkdir()
    evals = [{"step": 100, "success": 0.1, "success_online": 0.0}, {"step": 200, "success": 0.3, "success_online": 0.2}]
    (stopped / "progress.json").write_text(json.dumps({"updates": 10, "evals": evals}))
    report = load_report()

    def rows(argv):
        report.main(["--results", str(tmp_path), *argv])
        return {line.split(" | ")[1]: line.split(" | ") for line in (tmp_path / "results.md").read_text().splitlines()
                if line.startswith("| T |")}

    assert len(rows([])) == 1
    included = rows(["--include-stopped"])
    averaged = included[report.LABELS["rlingua-ep50-im5-actor512"] + report.STOPPED]
    live = included[report.LABELS["rlingua-ep50-im5-actor512"] + report.LIVE_ACTOR + report.STOPPED]
    assert averaged[2] == ">200" and averaged[4] == "0.30" and live[4] == "0.20"
