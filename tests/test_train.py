"""End-to-end runs of the trainer (``rlingua train``; small budgets), checkpoints and resumes."""
import json
import os
import re
from pathlib import Path

import pytest
import torch
from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer

from torchrl_rlingua.evaluation import eval_round_seed
from torchrl_rlingua.train import ConfigError, resolve, train
from torchrl_rlingua.train.config import config_parser, overrides_from_namespace
from torchrl_rlingua.train.evaluator import CONTROLLER_EVAL_ROUND, INITIAL_EVAL_ROUND


class _Trainer:
    """``main(flags)``: what ``rlingua train <flags>`` runs, returning its summary."""

    @staticmethod
    def main(argv):
        return train(resolve(overrides_from_namespace(config_parser().parse_args(argv))))


def load_script():
    return _Trainer


def load_buffer(run: Path, name: str, capacity: int = 400):
    folder = next((run / "checkpoint" / "components").glob(f"*-{name}"))
    rb = TensorDictReplayBuffer(storage=LazyTensorStorage(capacity))
    rb.loads(folder)
    return rb


def test_checkpoint_then_resume_continues_buffers_and_selector(tmp_path):
    train = load_script()
    args = ["--total-steps", "400", "--eval-interval", "200", "--eval-episodes", "2", "--learning-starts", "50",
            "--batch-size", "32", "--out", str(tmp_path), "--no-progress", "--lambda-annl", "0.999"]
    first = train.main(args + ["--stop-after", "200"])
    assert first == {"frames": 200, "finished": False, "out": str(tmp_path), "resume_with": "--resume"}
    llm_a, rl_a = load_buffer(tmp_path, "llm_buffer"), load_buffer(tmp_path, "rl_buffer")
    progress_a = json.loads((tmp_path / "progress.json").read_text())

    second = train.main(args + ["--resume"])
    assert second["finished"] and second["frames"] == 400
    llm_b, rl_b = load_buffer(tmp_path, "llm_buffer"), load_buffer(tmp_path, "rl_buffer")
    # The resumed run kept every stored transition and appended new ones after them.
    for a, b in ((llm_a, llm_b), (rl_a, rl_b)):
        assert len(b) > len(a) > 0
        torch.testing.assert_close(a[:]["observation"], b[: len(a)]["observation"])
    # Nothing lost: the episode interrupted by the stop was flushed at resume, only the last is in flight.
    assert len(llm_b) + len(rl_b) + second["pending"] == 400
    assert (second["routed_llm"], second["routed_rl"]) == (len(llm_b), len(rl_b))
    progress_b = json.loads((tmp_path / "progress.json").read_text())
    assert progress_b["updates"] > progress_a["updates"]
    p_a = progress_a["evals"][-1]["p"]
    p_b = progress_b["evals"][-1]["p"]
    assert p_a == pytest.approx(0.25 * 0.999**200, rel=1e-6)
    assert p_b == pytest.approx(0.25 * 0.999**400, rel=1e-6)
    wall = [e["wall_time"] for e in progress_b["evals"]]
    assert wall[-1] > progress_a["elapsed"] >= wall[0]  # wall time counts across the resume
    assert (tmp_path / "learning_curve.png").stat().st_size > 1000


def test_short_training_run_solves_reach(tmp_path):
    summary = load_script().main(["--total-steps", "1500", "--eval-interval", "500", "--eval-episodes", "20",
                                  "--out", str(tmp_path), "--no-progress", "--seed", "1"])
    assert summary["final_success"] >= 0.8
    rows = (tmp_path / "eval.csv").read_text().splitlines()
    assert rows[0] == "step,success,return,wall_time,p,success_target,success_final,success_ever" and len(rows) == 5
    assert [int(r.split(",")[0]) for r in rows[1:]] == [0, 500, 1000, 1500]  # the curve starts at step 0
    # five evaluation rounds (the controller's and four of the policy's) are timed apart from training
    assert summary["eval_seconds"] > 0 and summary["training_steps_per_second"] > summary["steps_per_second"]


def test_plain_td3_checkpoints_without_controller_data(tmp_path):
    train = load_script()
    args = ["--total-steps", "200", "--eval-interval", "100", "--eval-episodes", "1", "--learning-starts", "50",
            "--batch-size", "16", "--out", str(tmp_path), "--no-progress", "--no-controller"]
    assert not train.main(args + ["--stop-after", "100"])["finished"]
    # --stop-at counts the steps before the resume: at 100 already, a stop at 100 collects nothing more
    assert train.main(args + ["--resume", "--stop-at", "100"])["frames"] == 100
    # The run's own settings come back with --resume alone; a flag that contradicts one is a one-line error.
    with pytest.raises(ConfigError, match="--resume: --batch-size 32 differs from the run's own setting \\(16\\)"):
        train.main(["--out", str(tmp_path), "--resume", "--batch-size", "32"])
    summary = train.main(["--out", str(tmp_path), "--resume", "--no-progress"])
    assert summary["finished"] and summary["routed_llm"] == 0 and summary["routed_rl"] + summary["pending"] == 200
    config = json.loads((tmp_path / "config.json").read_text())
    assert config["method"] == "td3" and config["batch_size"] == 16 and config["total_steps"] == 200


def test_a_resume_may_change_the_budget_and_the_buffers_keep_their_capacity(tmp_path):
    """PandaReach relabels with HER, whose goal store is sized by the buffers' capacity, fixed when the
    run started (``min(buffer_size, total_steps)``); a resume with another --total-steps keeps it."""
    train = load_script()
    args = ["--eval-interval", "200", "--eval-episodes", "1", "--learning-starts", "50", "--batch-size", "16",
            "--out", str(tmp_path), "--no-progress"]
    assert train.main(args + ["--total-steps", "200"])["finished"]
    assert json.loads((tmp_path / "run.json").read_text())["replay_capacity"] == 200
    longer = train.main(args + ["--resume", "--total-steps", "300"])
    assert longer["finished"] and longer["frames"] == 300
    rl = load_buffer(tmp_path, "rl_buffer", capacity=200)
    assert rl.storage.max_size == 200 and len(rl) == 200  # full: the oldest were overwritten, as in any FIFO buffer
    assert json.loads((tmp_path / "config.json").read_text())["total_steps"] == 300
    # the budget back under the capacity: still the saved capacity (run.json), not min(buffer_size, 250)
    assert train.main(args + ["--resume", "--total-steps", "350", "--stop-at", "350"])["frames"] == 350
    assert json.loads((tmp_path / "run.json").read_text())["replay_capacity"] == 200


def test_a_resume_that_fails_leaves_the_run_folder_as_it_was(tmp_path, capsys):
    from torchrl_rlingua.cli import main as cli_main

    train = load_script()
    args = ["--total-steps", "100", "--eval-interval", "100", "--eval-episodes", "1", "--learning-starts", "50",
            "--batch-size", "16", "--out", str(tmp_path), "--no-progress"]
    train.main(args)
    saved = {name: (tmp_path / name).read_text() for name in ("config.json", "run.json")}
    # a checkpoint that does not fit this run (buffers of another size) is one line, and nothing is rewritten
    (tmp_path / "run.json").write_text(saved["run.json"].replace('"replay_capacity": 100', '"replay_capacity": 50'))
    saved["run.json"] = (tmp_path / "run.json").read_text()
    assert cli_main(["train", "--out", str(tmp_path), "--resume", "--total-steps", "200"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("rlingua train: error: --resume: the checkpoint in") and "\n" not in err, err
    assert {name: (tmp_path / name).read_text() for name in saved} == saved
    (tmp_path / "config.json").write_text("{not json")
    for command in (["train", "--out", str(tmp_path), "--resume"], ["eval", str(tmp_path), "--episodes", "1"]):
        assert cli_main(command) == 2
        err = capsys.readouterr().err.strip()
        assert "config.json is not valid JSON" in err and "damaged" in err and "\n" not in err, err


def test_p_min_keeps_the_controller_acting_after_the_decay(tmp_path):
    summary = load_script().main(["--total-steps", "300", "--eval-interval", "300", "--eval-episodes", "1",
                                  "--learning-starts", "50", "--batch-size", "16", "--out", str(tmp_path),
                                  "--no-progress", "--lambda-annl", "0.9", "--p-min", "0.2"])
    progress = json.loads((tmp_path / "progress.json").read_text())
    assert progress["evals"][-1]["p"] == pytest.approx(0.2)
    # Without the floor p < 1e-13 after 300 steps: almost no controller steps after the first ~30.
    routed = summary["routed_llm"] / (summary["routed_llm"] + summary["routed_rl"])
    assert 0.12 < routed < 0.35


def test_episode_mixing_runs_and_resumes(tmp_path):
    train = load_script()
    args = ["--total-steps", "400", "--eval-interval", "200", "--eval-episodes", "1", "--learning-starts", "50",
            "--batch-size", "16", "--out", str(tmp_path), "--no-progress", "--mix-episodes", "--p-llm", "0.5",
            "--p-min", "0.5"]
    assert not train.main(args + ["--stop-after", "200"])["finished"]
    summary = train.main(args + ["--resume"])
    routed = summary["routed_llm"] + summary["routed_rl"]
    assert summary["finished"] and routed + summary["pending"] == 400
    # Controller episodes on Reach end in ~5 steps, the policy's early ones run 50: far fewer
    # controller steps than the per-step share of 0.5.
    assert 0 < summary["routed_llm"] < 0.3 * routed



@pytest.mark.parametrize("vector_env", ["serial", "parallel"])
def test_batched_envs_train_and_resume_with_nothing_lost(tmp_path, vector_env):
    train = load_script()
    args = ["--total-steps", "400", "--eval-interval", "200", "--eval-episodes", "1", "--learning-starts", "50",
            "--batch-size", "16", "--out", str(tmp_path), "--no-progress", "--p-llm", "0.5", "--lambda-annl", "1",
            "--num-envs", "2", "--vector-env", vector_env]
    assert not train.main(args + ["--stop-after", "200"])["finished"]
    summary = train.main(args + ["--resume"])
    routed = summary["routed_llm"] + summary["routed_rl"]
    assert summary["finished"] and summary["frames"] == 400 and routed + summary["pending"] == 400
    assert 0.3 * routed < summary["routed_llm"] < 0.7 * routed
    llm, rl = load_buffer(tmp_path, "llm_buffer"), load_buffer(tmp_path, "rl_buffer")
    assert (len(llm), len(rl)) == (summary["routed_llm"], summary["routed_rl"])


def test_frames_per_batch_must_split_over_the_envs(tmp_path, capsys):
    from torchrl_rlingua.train.config import ConfigError

    with pytest.raises(ConfigError, match="frames-per-batch 50 is not a multiple of --num-envs 3"):
        load_script().main(["--num-envs", "3", "--out", str(tmp_path), "--no-progress"])

def test_warmup_steps_are_the_controllers_alone(tmp_path):
    summary = load_script().main(["--total-steps", "300", "--eval-interval", "300", "--eval-episodes", "1",
                                  "--learning-starts", "50", "--batch-size", "16", "--out", str(tmp_path),
                                  "--no-progress", "--warmup-steps", "150", "--p-llm", "0"])
    # Every step of the first 150 is the controller's (its Reach episodes end within the warm-up or
    # continue under the policy, flagged per step), none after.
    assert summary["routed_llm"] == 150
    assert summary["routed_rl"] + summary["pending"] == 150


def test_obs_norm_statistics_are_checkpointed_and_resumed(tmp_path):
    from torchrl.checkpoint import Checkpoint
    from torchrl_rlingua.models import InputNormalizer

    def saved_normalizer():
        norm = InputNormalizer(["observation", "desired_goal"])
        Checkpoint(normalizer=norm).load(tmp_path / "checkpoint", components=["normalizer"])
        return norm

    train = load_script()
    args = ["--total-steps", "200", "--eval-interval", "100", "--eval-episodes", "1", "--learning-starts", "50",
            "--batch-size", "16", "--out", str(tmp_path), "--no-progress", "--obs-norm"]
    train.main(args + ["--stop-after", "100"])
    assert "observations=100" in repr(saved_normalizer())
    train.main(args + ["--resume"])
    norm = saved_normalizer()
    assert "observations=200" in repr(norm)  # 100 restored + 100 new, not restarted from zero
    obs = load_buffer(tmp_path, "rl_buffer", capacity=200)[:]
    z = norm(torch.cat([obs["observation"], obs["desired_goal"]], -1))
    assert z.abs().mean() < 2 and z.std() > 0.3  # the inputs the networks saw were z-scored


def test_updates_wait_for_the_first_finished_episode(tmp_path):
    """learning_starts below an episode's length: the buffers fill only when an episode ends."""
    summary = load_script().main(["--total-steps", "120", "--frames-per-batch", "10", "--learning-starts", "10",
                                  "--eval-interval", "120", "--eval-episodes", "1", "--batch-size", "16",
                                  "--out", str(tmp_path), "--no-progress", "--no-controller"])
    assert summary["finished"]
    assert json.loads((tmp_path / "progress.json").read_text())["updates"] > 0


def test_a_resumed_run_continues_the_eval_rounds(tmp_path, monkeypatch):
    """Evals after a resume see new episodes, not the first rounds' again; step 0 has a round of its own."""
    from torchrl_rlingua.train import evaluator

    seeds = []
    evaluate = evaluator.evaluate_policy
    monkeypatch.setattr(evaluator, "evaluate_policy",
                        lambda *a, seed, **kw: seeds.append(seed) or evaluate(*a, seed=seed, **kw))
    args = ["--total-steps", "200", "--eval-interval", "50", "--eval-episodes", "1", "--learning-starts", "50",
            "--batch-size", "16", "--out", str(tmp_path), "--no-progress", "--seed", "3"]
    load_script().main(args + ["--stop-after", "100"])
    load_script().main(args + ["--resume"])
    # The controller alone once, not again on resume; each round twice: the live and the target actor.
    rounds = [INITIAL_EVAL_ROUND, 0, 1, 2, 3]
    assert seeds == [eval_round_seed(3, CONTROLLER_EVAL_ROUND)] + [eval_round_seed(3, k) for k in rounds for _ in "lt"]
    assert len(set(seeds)) == 6


def test_a_rerun_with_the_same_seed_repeats_every_eval_and_weight(tmp_path):
    """One thread, same code and seed: the same run twice (what a rerun after a lost checkpoint relies on)."""
    from torchrl_rlingua.train import load_run

    args = ["--total-steps", "300", "--eval-interval", "100", "--eval-episodes", "2", "--learning-starts", "50",
            "--batch-size", "32", "--no-progress", "--seed", "5", "--threads", "1"]
    for name in "ab":
        load_script().main(args + ["--out", str(tmp_path / name)])

    def evals(name):
        return [{k: v for k, v in e.items() if k != "wall_time"}
                for e in json.loads((tmp_path / name / "progress.json").read_text())["evals"]]

    assert evals("a") == evals("b") and len(evals("a")) == 4
    weights = [load_run(tmp_path / name).load_actor()[0].state_dict() for name in "ab"]
    assert weights[0].keys() == weights[1].keys()
    for key in weights[0]:
        assert torch.equal(weights[0][key], weights[1][key]), key
    other = tmp_path / "other-seed"
    load_script().main([a if a != "5" else "6" for a in args] + ["--out", str(other)])
    assert not all(torch.equal(load_run(other).load_actor()[0].state_dict()[k], weights[0][k]) for k in weights[0])


def test_hidden_sizes_reach_the_networks_and_the_diagnostics(tmp_path):
    from torchrl_rlingua.train import load_run
    from torchrl_rlingua.train.builders import make_networks

    load_script().main(["--total-steps", "100", "--eval-interval", "100", "--eval-episodes", "1",
                        "--learning-starts", "50", "--batch-size", "16", "--out", str(tmp_path), "--no-progress",
                        "--hidden", "64", "32", "--actor-hidden", "48"])
    run = load_run(tmp_path)
    actor, _ = run.load_actor()  # the critics too: the checkpoint fails to load on a size mismatch

    def widths(module):
        return [p.shape[-2] for name, p in module.named_parameters() if name.endswith("weight")]

    assert widths(actor) == [48, 3]
    assert widths(make_networks(run.config, run.make_env()).critic) == [64, 32, 1]


def test_eval_average_is_evaluated_beside_the_live_actor_and_resumed(tmp_path, capsys):
    from tensordict import TensorDict
    from torchrl.checkpoint import Checkpoint
    from torchrl_rlingua.averaging import WeightAverage

    train = load_script()
    args = ["--total-steps", "300", "--eval-interval", "100", "--eval-episodes", "2", "--learning-starts", "50",
            "--batch-size", "16", "--out", str(tmp_path), "--no-progress", "--eval-average", "0.01",
            "--hidden", "32", "32"]
    train.main(args + ["--stop-after", "200"])

    def saved_average():
        from torchrl_rlingua.envs import make_task_env
        from torchrl_rlingua.models import make_td3_actor_critic

        actor = make_td3_actor_critic(make_task_env("PandaReach"), [32, 32])[0]
        average = WeightAverage(TensorDict.from_module(actor), tau=0.01)
        Checkpoint(actor_average=average).load(tmp_path / "checkpoint", components=["actor_average"])
        return average.average.data

    first = saved_average()
    train.main(args + ["--resume"])
    second = saved_average()
    # The resumed run kept updating the restored average (every tensor moved).
    moved = (second - first).abs().sum()
    assert all(v.abs().sum() > 0 for v in moved.values(True, True))
    with open(tmp_path / "eval.csv") as f:
        header, *rows = [line.strip().split(",") for line in f]
    assert "success_online" in header and "success_target" in header and len(rows) == 4  # step 0, 100, 200, 300
    from torchrl_rlingua.train import load_run
    from torchrl_rlingua.train.evaluator import deployed_weights

    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["deployed"] == deployed_weights(load_run(tmp_path).evals) == load_run(tmp_path).deployed
    last = load_run(tmp_path).evals[-1]  # the final success is the handed-over weights'
    column = {"average": "success", "live": "success_online", "target": "success_target"}[summary["deployed"]]
    assert summary["final_success"] == float(last[column])
    # `rlingua eval` plays every weight set and says which one the run hands over.
    from torchrl_rlingua.cli import main as cli

    assert cli(["eval", str(tmp_path), "--episodes", "2"]) == 0
    heldout = json.loads((tmp_path / "heldout.json").read_text())
    assert set(heldout["heldout"]) == {"live", "target", "average"} and heldout["deployed"] == summary["deployed"]
    out = capsys.readouterr().out
    assert f"{summary['deployed']} (deployed)" in out
    # The controller played the same two held-out episodes, and every entry says how its failures failed.
    assert heldout["controller"]["episodes"] == 2 and heldout["controller"]["success"] == 1.0  # Reach's solves it
    for entry in [*heldout["heldout"].values(), heldout["controller"]]:
        failures = entry["failures"]
        assert failures["episodes"] == 2 and failures["failed"] == round(2 * (1 - entry["success"]))
        assert bool(failures["diagnostics"]) == (failures["failed"] > 0)
    assert "controller: 0 of 2 failed" in out


@pytest.mark.parametrize("flags, message", [
    (["--episodes", "-1"], "argument --episodes: must be >= 0, got -1"),
    (["--against-controller", "-3"], "argument --against-controller: must be >= 0, got -3"),
    (["--video", "{tmp}/clip.avi"], "write a .gif or an .mp4, not .avi"),
    (["--video", "{tmp}/absent/clip.gif"], "no such folder"),
    (["--video", "{tmp}/clip.gif", "--video-episodes", "0"], "argument --video-episodes: must be >= 1, got 0"),
    (["--threads", "two"], "argument --threads: must be a whole number, got 'two'"),
])
def test_eval_checks_its_flags_before_playing_any_episode(flags, message, tmp_path, capsys):
    from torchrl_rlingua.cli import main as cli

    # tmp_path is not a run folder: a flag checked first answers before that is found out
    try:
        code = cli(["eval", str(tmp_path), *[f.format(tmp=tmp_path) for f in flags]])
    except SystemExit as exit:  # argparse's own errors
        code = exit.code
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert code == 2 and err.startswith("rlingua eval: error: ") and message in err, err


def test_the_deployed_weights_are_the_better_of_the_last_five_evals():
    from torchrl_rlingua.train.evaluator import deployed_weights

    def evals(average, live):
        return [{"step": 100 * i, "success": a, "success_online": l} for i, (a, l) in enumerate(zip(average, live))]

    assert deployed_weights(evals([0.2] * 6, [0.3] * 6)) == "live"
    assert deployed_weights(evals([0.3] * 6, [0.3] * 6)) == "average"  # a tie keeps the average
    # Only the last five count: the live actor's early lead and late collapse give the average.
    assert deployed_weights(evals([0.0, 0.5, 0.5, 0.5, 0.5, 0.5], [1.0, 0.4, 0.4, 0.4, 0.4, 0.4])) == "average"
    assert deployed_weights(evals([0.9, 0.1], [0.0, 0.5]), window=1) == "live"
    # eval.csv's strings; a run without the average hands over its live actor.
    assert deployed_weights([{"success": "0.1", "success_online": "0.4"}]) == "live"
    assert deployed_weights([{"success": 0.9, "success_online": ""}]) == "live"
    with pytest.raises(ValueError, match="window"):
        deployed_weights([], window=0)


def test_the_target_actor_is_handed_over_where_its_last_five_evals_are_best():
    from torchrl_rlingua.train.evaluator import deployed_weights, success_of

    def evals(live, target, average=None):
        rows = [{"step": 100 * i, "success": l, "success_target": t} for i, (l, t) in enumerate(zip(live, target))]
        if average is not None:
            for row, a in zip(rows, average):
                row.update(success=a, success_online=row["success"])
        return rows

    assert deployed_weights(evals([0.5] * 6, [0.6] * 6)) == "target"
    assert deployed_weights(evals([0.6] * 6, [0.6] * 6)) == "live"  # a tie keeps the live actor
    assert deployed_weights(evals([0.5] * 6, [0.6] * 6, average=[0.7] * 6)) == "average"
    assert deployed_weights(evals([0.5] * 6, [0.8] * 6, average=[0.7] * 6)) == "target"
    # Evals from before the target was evaluated do not count: the window is the last five that played it.
    older = [{"step": 100 * i, "success": 1.0} for i in range(5)]
    assert deployed_weights(older + evals([0.2] * 2, [0.3] * 2)) == "target"
    entry = evals([0.2], [0.3], average=[0.1])[0]
    assert (success_of(entry, "average"), success_of(entry, "live"), success_of(entry, "target")) == (0.1, 0.2, 0.3)
    with pytest.raises(KeyError, match="target"):
        success_of({"success": 0.5}, "target")


def test_the_evaluator_plays_the_target_weights_then_restores_the_live_ones(monkeypatch):
    import torch
    from tensordict import TensorDict
    from torchrl_rlingua.train import evaluator as evaluator_module

    actor = torch.nn.Linear(2, 1)
    torch.nn.init.constant_(actor.weight, 0.25)
    target = TensorDict.from_module(actor).data.clone().apply(lambda t: torch.full_like(t, 0.75))
    played = []

    class Result:
        def __init__(self, rate):
            self.success_rate = self.final_success_rate = self.ever_success_rate = rate
            self.mean_return = 0.0

    def fingerprint(env, policy, episodes, seed):  # "success" = the weight the policy plays with
        played.append(seed)
        return Result(float(policy.weight.detach()[0, 0]))

    monkeypatch.setattr(evaluator_module, "evaluate_policy", fingerprint)
    entry = evaluator_module.TrainingEvaluator(None, actor, episodes=1, seed=0, target=target)(100, 3, 0.1)
    assert (entry["success"], entry["success_target"]) == (0.25, 0.75)
    assert float(actor.weight.detach()[0, 0]) == 0.25 and len(set(played)) == 1  # live weights back; the same episodes
    assert "success_target" not in evaluator_module.TrainingEvaluator(None, actor, episodes=1, seed=0)(100, 3, 0.1)


def test_the_target_actor_eval_plays_the_target_weights(tmp_path):
    from torchrl_rlingua.evaluation import eval_round_seed, evaluate_policy
    from torchrl_rlingua.train import load_run
    from torchrl_rlingua.train.evaluator import deployed_weights

    load_script().main(["--task", "PandaReach", "--total-steps", "200", "--eval-interval", "100",
                        "--eval-episodes", "3", "--learning-starts", "50", "--batch-size", "16",
                        "--out", str(tmp_path), "--no-progress", "--hidden", "32", "32"])
    run = load_run(tmp_path)
    assert run.config.eval_target and all("success_target" in e for e in run.evals)
    env = run.make_env()
    actor, weights = run.load_actor(env)
    apart = (weights["live"] - weights["target"]).abs().sum()
    assert all(v > 0 for v in apart.values(True, True))  # 150 updates apart
    last_round = sum(1 for e in run.evals if int(e["step"]) > 0) - 1  # the final eval, right before the checkpoint
    for name, column in (("target", "success_target"), ("live", "success")):
        with weights[name].to_module(actor):
            played = evaluate_policy(env, actor, 3, seed=eval_round_seed(run.config.seed, last_round))
        assert played.success_rate == float(run.evals[-1][column]), name
    assert run.deployed == deployed_weights(run.evals) == json.loads((tmp_path / "summary.json").read_text())["deployed"]


def test_heldout_split_counts_each_episode_once_on_the_side_its_condition_puts_it(tmp_path, capsys):
    from conftest import load_repo_script

    load_script().main(["--total-steps", "100", "--eval-interval", "100", "--eval-episodes", "1",
                        "--learning-starts", "50", "--batch-size", "16", "--out", str(tmp_path), "--no-progress"])
    split = load_repo_script("benchmarks/heldout_split.py")
    split.main([str(tmp_path), "target_position[2] > 0.15", "--episodes", "6"])
    lines = capsys.readouterr().out.splitlines()
    rows = {line.split()[0]: line for line in lines[1:]}
    assert set(rows) == {"live", "target", "controller"}
    counts = [int(n) for n in re.findall(r" of (\d+)", rows["controller"])]
    assert sum(counts) == 6 and 0 < counts[0] < 6  # PandaReach's targets lie above and below 15 cm
    assert rows["controller"].split()[1] == "1.000"  # Reach's controller solves every one
    with pytest.raises(NameError):
        split.main([str(tmp_path), "open('/etc/passwd')", "--episodes", "1"])


def test_on_the_cpu_device_every_part_is_where_the_config_says(tmp_path):
    """``--device cpu`` (the default): networks, losses, optimiser state, buffers and the acting actor."""
    from torchrl_rlingua.train import builders as B

    cfg = resolve({"task": "PandaReach", "total_steps": 200, "device": "cpu", "buffers_on_device": True}).config
    env = B.make_env(cfg, seed=0)
    nets = B.make_networks(cfg, env)
    loss, _ = B.make_loss(cfg, nets.actor, nets.critic, env)
    buffers = B.make_replay_buffers(cfg, env)
    device = B.resolve_device(cfg)
    assert device == torch.device("cpu") and nets.acting_actor is nets.actor  # no copy on the CPU
    assert {p.device for p in loss.parameters()} == {device}
    assert buffers.rl_buffer.storage.device == device and buffers.goal_store.goals.device == device
    auto = resolve({"task": "PandaReach", "device": "auto"}).config
    assert B.resolve_device(auto).type == ("cuda" if torch.cuda.is_available() else "cpu")


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_on_cuda_the_learner_is_on_the_gpu_and_the_envs_act_on_the_cpu(tmp_path):
    summary = load_script().main(["--device", "cuda", "--total-steps", "200", "--eval-interval", "100",
                                  "--eval-episodes", "2", "--learning-starts", "50", "--batch-size", "32",
                                  "--out", str(tmp_path), "--no-progress"])
    assert summary["finished"]


def test_a_cli_run_writes_a_plain_log_without_colour_codes_or_simulator_noise(tmp_path):
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "torchrl_rlingua", "train", "--task", "PandaReach", "--total-steps", "150",
                          "--eval-interval", "150", "--eval-episodes", "2", "--no-progress", "--out", str(tmp_path / "run")],
                         capture_output=True, text=True, timeout=600, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert out.returncode == 0, out.stderr[-2000:]
    text = out.stdout + out.stderr
    assert "\033[" not in text and "argv[0]" not in text and "Initialized LazyTensorStorage" not in text, text[:2000]
    assert (tmp_path / "run" / "summary.json").exists()


def test_against_controller_measures_the_gap_at_the_states_the_actor_visits(tmp_path):
    """With the actor's weights zeroed (action 0 everywhere) the gap is the controller's own |action|
    at the states a do-nothing policy visits, recomputed here independently."""
    from torchrl_rlingua.evaluation import eval_round_seed
    from torchrl_rlingua.train import load_run
    from torchrl_rlingua.train.builders import make_controller
    from torchrl_rlingua.train.deviation import action_dim_names, format_deviations, policy_against_controller
    from torchrl_rlingua.train.heldout import FIRST_HELDOUT_ROUND

    load_script().main(["--total-steps", "100", "--eval-interval", "100", "--eval-episodes", "1", "--learning-starts",
                        "50", "--batch-size", "16", "--out", str(tmp_path), "--no-progress"])
    run = load_run(tmp_path)
    original = run.load_actor

    def zeroed(env=None):
        actor, sets = original(env)
        sets["live"].apply_(torch.zeros_like)
        return actor, sets

    run.load_actor = zeroed
    deviation, = policy_against_controller(run, episodes=2, weights=["live"])
    env = run.make_env()
    env.set_seed(eval_round_seed(run.config.seed, FIRST_HELDOUT_ROUND))
    controller = make_controller(run.config, env)
    expected = []
    for _ in range(2):
        traj = env.rollout(10_000, lambda td: td.set("action", torch.zeros(3)), break_when_any_done=True)
        expected.append(torch.cat([controller(traj[t:t + 1].clone())["action"] for t in range(traj.shape[0])]).abs())
    expected = torch.cat(expected)
    assert deviation.success == 0.0 and deviation.mean_length == expected.shape[0] / 2 == 50
    torch.testing.assert_close(torch.tensor(deviation.gap_all), expected.mean(0))
    assert deviation.gap_stalled is not None and deviation.sign_flips == [0.0, 0.0, 0.0]  # a zero action flips nothing
    text = format_deviations([deviation], action_dim_names(env.action_layout))
    assert text.startswith("live: success 0.00 over 2 held-out episodes") and "gripper_displacement[2]" in text


def test_sigterm_stops_the_run_at_the_next_batch_with_a_checkpoint_that_resumes(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    run = tmp_path / "run"
    flags = ["--task", "PandaReach", "--total-steps", "100000", "--eval-interval", "100000", "--eval-episodes", "1",
             "--learning-starts", "50", "--batch-size", "16", "--hidden", "32", "32", "--no-progress", "--out", str(run)]
    proc = subprocess.Popen([sys.executable, "-m", "torchrl_rlingua", "train", *flags], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "OMP_NUM_THREADS": "1"})
    try:
        deadline = time.time() + 900
        while not any(run.rglob("*p_llm*")):  # the logger's first line: the loop has collected a batch
            assert proc.poll() is None and time.time() < deadline, proc.stderr.read()[-2000:] if proc.poll() else "no batch"
            time.sleep(0.5)
        proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=900)
    finally:
        proc.kill()
    assert proc.returncode == 0, err[-2000:]
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["stopped_by"] == "SIGTERM" and not summary["finished"] and 0 < summary["frames"] < 100000
    assert "SIGTERM: the run stops after this batch" in err
    progress = json.loads((run / "progress.json").read_text())
    assert progress["updates"] > 0 and (run / "checkpoint" / "manifest.json").exists()
    resumed = train(resolve(overrides_from_namespace(config_parser().parse_args(
        ["--out", str(run), "--resume", "--no-progress", "--stop-at", str(summary["frames"] + 50)]))))
    assert resumed["frames"] == summary["frames"] + 50
