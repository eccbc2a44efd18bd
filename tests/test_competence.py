"""The ``competence`` schedule: C(s) fitted on the controller's own episodes, p · C(s) in the mixer, C(s) as
the imitation rows' weight in the loss, and a run that fits it once and resumes with it."""
import json

import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModuleBase

from conftest import make_small_policy
from test_collector import build, collect_all
from test_loss import fake_batch
from torchrl_rlingua.controllers.competence import ControllerCompetence, fit_competence
from torchrl_rlingua.envs import make_panda_env
from torchrl_rlingua.objectives import TD3BCLoss


def synthetic_episodes(n_episodes=120, steps=10, seed=0):
    """Episodes whose outcome is decided by the sign of their first coordinate (states drift a little)."""
    g = torch.Generator().manual_seed(seed)
    start = torch.randn(n_episodes, 1, 3, generator=g)
    states = (start + 0.05 * torch.randn(n_episodes, steps, 3, generator=g)).reshape(-1, 3)
    solved = (start[:, 0, 0] > 0).repeat_interleave(steps)
    episode = torch.arange(n_episodes).repeat_interleave(steps)
    return states, solved, episode


def test_an_unfitted_competence_is_one_half_everywhere():
    c = ControllerCompetence(["observation"], 3)
    out = c(TensorDict(observation=torch.randn(5, 3), batch_size=[5]))["controller_competence"]
    assert out.shape == (5, 1) and torch.allclose(out, torch.full((5, 1), 0.5))


def test_fit_learns_where_the_controller_fails_and_leaves_the_global_rng_alone():
    states, solved, episode = synthetic_episodes()
    c = ControllerCompetence(["x"], 3)
    before = torch.random.get_rng_state()
    fit = fit_competence(c, states, solved, episode, steps=600, seed=1)
    assert torch.equal(torch.random.get_rng_state(), before)
    assert fit.episodes == 120 and fit.states == 1200 and fit.heldout_episodes == 24
    assert fit.heldout_accuracy >= 0.9 > fit.majority_accuracy
    assert abs(fit.solved_rate - float(solved.float().mean())) < 1e-6
    probe = TensorDict(x=torch.tensor([[1.5, 0.0, 0.0], [-1.5, 0.0, 0.0]]), batch_size=[2])
    good, bad = c(probe)["controller_competence"].squeeze(-1).tolist()
    assert good > 0.8 and bad < 0.2
    again = ControllerCompetence(["x"], 3)
    fit_competence(again, states, solved, episode, steps=600, seed=1)  # seeded: the same fit
    torch.testing.assert_close(again(probe)["controller_competence"], c(probe)["controller_competence"])


class HalfSpaceCompetence(TensorDictModuleBase):
    """C(s) = 1 where the target's x is positive, else 0."""

    in_keys, out_keys = ["desired_goal"], ["controller_competence"]

    def forward(self, td):
        td.set("controller_competence", (td.get("desired_goal")[..., :1] > 0).float())
        return td


def test_the_controller_acts_only_where_it_is_competent_and_the_steps_carry_c():
    collector, llm, rl, _, _ = build(1.0, competence=HalfSpaceCompetence(), total=600, fpb=100)
    data = collect_all(collector)
    collector.shutdown()
    flags = data["from_controller"].reshape(-1)
    competent = data["desired_goal"][..., 0].reshape(-1) > 0
    assert 0 < competent.sum() < competent.numel()  # both kinds of state were visited
    assert torch.equal(flags, competent)  # p = 1: the controller acts exactly where C(s) = 1
    stored = torch.cat([llm[:]["controller_competence"], rl[:]["controller_competence"]]).reshape(-1)
    assert len(stored) == 600 and set(stored.unique().tolist()) == {0.0, 1.0}
    assert (llm[:]["controller_competence"] == 1).all() and (rl[:]["controller_competence"] == 0).all()


def test_the_loss_weighs_imitation_and_label_rows_by_the_data():
    env = make_panda_env("PandaReach", seed=0)
    actor, critic, _ = make_small_policy(env)
    loss = TD3BCLoss(actor, critic, action_spec=env.action_spec, lambda_label=2.0)
    td = fake_batch()
    td["controller_action"] = torch.rand(64, 3) * 2 - 1
    td["controller_ok"] = torch.ones(64, 1, dtype=torch.bool)
    w_ctrl, w_rl = torch.rand(64, 1), torch.rand(64, 1)
    td["controller", "controller_competence"] = w_ctrl
    td["controller_competence"] = w_rl
    with torch.no_grad():
        pred_ctrl = actor(td["controller"].select("observation", "desired_goal").clone())["action"]
        pred_rl = actor(td.select("observation", "desired_goal").clone())["action"]
    imitation = ((pred_ctrl - td["controller", "action"]).pow(2).sum(-1) * w_ctrl.squeeze(-1)).mean()
    label = 2.0 * ((pred_rl - td["controller_action"]).pow(2).sum(-1) * w_rl.squeeze(-1)).mean()
    torch.testing.assert_close(loss.imitation_loss(td).detach(), imitation)
    torch.testing.assert_close(loss.label_loss(td).detach(), label)
    _, metadata = loss.actor_loss(td)  # the fused path agrees
    torch.testing.assert_close(metadata["loss_imitation"], imitation + label)
    td["controller", "controller_competence"] = torch.zeros(64, 1)
    assert loss.imitation_loss(td).item() == 0.0


def test_a_run_fits_the_competence_once_and_resumes_with_it(tmp_path):
    from torchrl_rlingua.cli import main

    argv = ["train", "--controller-variant", "xy-swapped", "--schedule", "competence", "--competence-episodes", "12",
            "--eval-interval", "100", "--eval-episodes", "3", "--learning-starts", "50", "--batch-size", "16",
            "--hidden", "32", "32", "--out", str(tmp_path), "--no-progress"]
    assert main([*argv, "--total-steps", "200", "--stop-at", "100"]) == 0
    fitted = json.loads((tmp_path / "progress.json").read_text())["competence"]
    assert fitted["episodes"] == 12 and fitted["heldout_episodes"] == 2 and 0 < fitted["mean_competence"] < 1
    manifest = json.loads((tmp_path / "checkpoint" / "manifest.json").read_text())
    assert "competence" in manifest["components"]
    assert main([*argv, "--total-steps", "200", "--resume"]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["finished"] and summary["competence"] == fitted  # restored, not refitted


def test_competence_split_reports_a_polished_controller_competent_on_both_sides(capsys):
    import re

    import pytest

    from conftest import load_repo_script

    split = load_repo_script("benchmarks/competence_split.py")
    split.main(["PandaReach", "target_position[2] > 0.15", "--fit-episodes", "10", "--episodes", "8"])
    lines = capsys.readouterr().out.splitlines()
    fit = json.loads(lines[0])
    assert fit["episodes"] == 10 and fit["solved_rate"] == 1.0
    sides = [re.search(r"(\d+) episodes: mean C at the first step ([\d.]+), the controller solved ([\d.]+)", line)
             for line in lines[2:4]]
    assert all(sides) and sum(int(m.group(1)) for m in sides) == 8
    assert all(float(m.group(2)) > 0.9 and m.group(3) == "1.000" for m in sides)  # Reach's controller never fails
    with pytest.raises(NameError):
        split.main(["PandaReach", "open('/etc/passwd')", "--fit-episodes", "10", "--episodes", "1"])
