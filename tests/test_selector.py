import math

import pytest
import torch

from torchrl_rlingua.collectors import DecayingBernoulliSelector


def test_decay_matches_repeated_multiplication():
    sel = DecayingBernoulliSelector(0.25, 0.99)
    p = 0.25
    for _ in range(300):
        sel.step(1)
        p *= 0.99
    assert sel.p == pytest.approx(p, rel=1e-9)
    sel.step(700)
    assert sel.p == pytest.approx(0.25 * 0.99**1000, rel=1e-9)


def test_p_min_floor_and_sampling_rate():
    sel = DecayingBernoulliSelector(0.5, 0.9, p_min=0.1)
    sel.step(1000)
    assert sel.p == pytest.approx(0.1)
    draws = sel.sample((20_000, 1))
    assert draws.dtype == torch.bool and draws.shape == (20_000, 1)
    assert abs(draws.float().mean().item() - 0.1) < 4 * math.sqrt(0.1 * 0.9 / 20_000)


def test_state_dict_round_trip():
    a = DecayingBernoulliSelector(0.25, 0.99995)
    a.step(12_345)
    b = DecayingBernoulliSelector(0.25, 0.99995)
    b.load_state_dict(a.state_dict())
    assert b.p == a.p and int(b.frames) == 12_345


def test_warmup_gives_the_controller_every_step_then_decays_from_p0():
    sel = DecayingBernoulliSelector(0.25, 0.99, warmup_frames=100)
    sel.step(99)
    assert sel.p == 1.0 and bool(sel.sample((1000, 1)).all())
    sel.step(1)
    assert sel.p == pytest.approx(0.25)
    sel.step(50)
    assert sel.p == pytest.approx(0.25 * 0.99**50, rel=1e-9)
    # Not state: a selector saved without a warm-up loads into one with it, and the reverse.
    DecayingBernoulliSelector(0.25, 0.99).load_state_dict(sel.state_dict())
    sel.load_state_dict(DecayingBernoulliSelector(0.25, 0.99).state_dict())


@pytest.mark.parametrize("kwargs", [dict(p0=1.5, decay=0.9), dict(p0=0.5, decay=0.0), dict(p0=0.2, decay=0.9, p_min=0.3),
                                    dict(p0=0.2, decay=0.9, warmup_frames=-1)])
def test_bad_config_is_refused(kwargs):
    with pytest.raises(ValueError):
        DecayingBernoulliSelector(**kwargs)


def test_per_step_draws_follow_p_and_the_seed():
    sel = DecayingBernoulliSelector(0.3, 1.0)
    draws = [d for _ in range(5_000) for d in sel.draws(4)]
    assert all(isinstance(d, bool) for d in draws[:10])
    assert abs(sum(draws) / len(draws) - 0.3) < 4 * math.sqrt(0.3 * 0.7 / len(draws))
    # Reseeding decides the draws, even with uniforms drawn ahead.
    torch.manual_seed(0)
    first = [sel.draws(1)[0] for _ in range(300)]
    torch.manual_seed(0)
    assert [sel.draws(1)[0] for _ in range(300)] == first
    torch.manual_seed(1)
    assert [sel.draws(1)[0] for _ in range(300)] != first
    assert sel.draws(3) != [] and DecayingBernoulliSelector(0.0, 1.0).draws(3) == [False] * 3
    assert DecayingBernoulliSelector(0.25, 0.99, warmup_frames=5).draws(2) == [True, True]
