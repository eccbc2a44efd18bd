"""The best weights a run keeps (``keep_best``) and when it hands them over."""
import json

import pytest
import torch
from tensordict import TensorDict

from torchrl_rlingua.train.best_weights import BEST_FILE, BestWeights, load_best_weights
from torchrl_rlingua.train.evaluator import deployed_weights


def entries(average, live):
    return [{"step": 100 * i, "success": a, "success_online": l} for i, (a, l) in enumerate(zip(average, live))]


def test_keeps_a_copy_of_the_set_with_the_best_window_and_a_tie_keeps_the_later():
    params = {"live": TensorDict({"w": torch.zeros(3)}, []), "average": TensorDict({"w": torch.zeros(3)}, [])}
    best = BestWeights(window=3)
    average = [0.0, 0.2, 0.4, 0.6, 0.8, 0.4, 0.2, 0.6]
    live = [0.0, 0.1, 0.9, 0.9, 0.9, 0.1, 0.0, 0.9]
    kept_at = []
    for i in range(len(average)):
        for name in params:
            params[name]["w"].fill_(float(i))  # the weights at eval i
        if best.observe(entries(average, live)[: i + 1], params.__getitem__):
            kept_at.append(i)
    # Windows of three: none before the third eval; the live actor's 0.333 at eval 2, 0.633 at eval 3
    # and 0.9 at eval 4; every later window is lower (eval 7: live 0.333, average 0.4).
    assert kept_at == [2, 3, 4]
    assert best.meta == {"step": 400, "weights": "live", "score": pytest.approx(0.9), "success": 0.9}
    # A copy: the live weights kept moving after eval 4, the kept ones did not.
    assert torch.equal(best.params["w"], torch.full((3,), 4.0))
    # A tie keeps the later weights.
    tie = BestWeights(window=1)
    for i, s in enumerate([0.5, 0.5]):
        params["live"]["w"].fill_(10.0 + i)
        tie.observe([{"step": 100 * k, "success": 0.5} for k in range(i + 1)], params.__getitem__)
    assert tie.meta["step"] == 100 and torch.equal(tie.params["w"], torch.full((3,), 11.0))


def test_saved_with_its_meta_and_restored_only_when_the_meta_matches(tmp_path):
    best = BestWeights(window=1)
    weights = TensorDict({"module": {"0": {"weight": torch.randn(4, 2)}}}, [])
    best.observe([{"step": 300, "success": 0.7}], lambda name: weights)
    best.save(tmp_path)
    params, meta = load_best_weights(tmp_path)
    assert meta == best.meta and torch.equal(params["module", "0", "weight"], weights["module", "0", "weight"])
    again = BestWeights(window=1)
    assert again.load(tmp_path, json.loads(json.dumps(best.meta))) and torch.equal(again.params["module", "0", "weight"],
                                                                   weights["module", "0", "weight"])
    # progress.json naming other weights than the file holds (a crash between the two writes): nothing kept.
    stale = BestWeights(window=1)
    assert not stale.load(tmp_path, {**best.meta, "step": 200}) and stale.meta is None and stale.params is None
    assert not BestWeights().load(tmp_path / "elsewhere", best.meta)
    # Unchanged since the last save: not written again.
    (tmp_path / BEST_FILE).unlink()
    best.save(tmp_path)
    assert not (tmp_path / BEST_FILE).exists()


def test_the_run_hands_over_the_kept_weights_only_when_their_window_beats_the_final_sets():
    evals = entries([0.0, 0.9, 0.9, 0.9, 0.9, 0.9, 0.5, 0.5, 0.5, 0.5, 0.5],
                    [0.0, 0.8, 0.8, 0.8, 0.8, 0.8, 0.6, 0.6, 0.6, 0.6, 0.6])
    kept = {"step": 500, "weights": "average", "score": 0.9, "success": 0.9}
    assert deployed_weights(evals, best=kept) == "best"
    assert deployed_weights(evals) == "live"  # without it: the better final set
    assert deployed_weights(evals, best={**kept, "score": 0.6}) == "live"  # a tie goes to the final weights
    assert deployed_weights(evals, best={**kept, "step": 1000}) == "live"  # kept at the last eval: the final weights
    with pytest.raises(ValueError, match="window"):
        BestWeights(window=0)


def test_a_run_keeps_its_best_weights_across_a_resume_and_eval_plays_them(tmp_path, capsys):
    from test_train import load_script

    from torchrl_rlingua.cli import main as cli
    from torchrl_rlingua.train import load_run
    from torchrl_rlingua.train.evaluator import DEPLOY_WINDOW, window_means

    args = ["--total-steps", "700", "--eval-interval", "100", "--eval-episodes", "2", "--learning-starts", "50",
            "--batch-size", "16", "--out", str(tmp_path), "--no-progress", "--hidden", "32", "32"]
    load_script().main(args + ["--stop-at", "400"])
    # The first full window (step 0 to 400) is kept: the weights of the checkpoint at 400.
    run = load_run(tmp_path)
    assert run.best["step"] == 400
    _, at_400 = run.load_actor()
    kept = at_400["best"]
    assert all(torch.equal(kept[k], at_400[run.best["weights"]][k]) for k in kept.keys(True, True))
    capsys.readouterr()
    load_script().main(args + ["--resume"])
    assert "does not hold the weights" not in capsys.readouterr().out  # restored from best_actor.pt
    run = load_run(tmp_path)
    evals = run.evals
    # The kept point is the latest eval whose window's mean is the highest of the run.
    scores = [max(window_means(evals[: i + 1], DEPLOY_WINDOW).values()) for i in range(DEPLOY_WINDOW - 1, len(evals))]
    top = max(scores)
    latest = max(i for i, s in enumerate(scores) if s > top - 1e-9) + DEPLOY_WINDOW - 1
    assert run.best["step"] == int(evals[latest]["step"]) and run.best["score"] == pytest.approx(top)
    assert run.summary["best"] == run.best and run.summary["deployed"] == run.deployed
    _, final = run.load_actor()
    same_as = {400: at_400[run.best["weights"]], 700: final[run.best["weights"]]}.get(run.best["step"])
    if same_as is not None:
        assert all(torch.equal(final["best"][k], same_as[k]) for k in same_as.keys(True, True))
    assert cli(["eval", str(tmp_path), "--episodes", "2", "--no-controller"]) == 0
    heldout = load_run(tmp_path).path.joinpath("heldout.json").read_text()
    assert '"best"' in heldout and "best" in capsys.readouterr().out
