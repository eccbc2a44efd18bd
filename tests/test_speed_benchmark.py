"""benchmarks/speed.py's collection comparison: every collector does the same env work."""
import importlib.util
from pathlib import Path

import pytest

SPEED = Path(__file__).resolve().parents[1] / "benchmarks" / "speed.py"


def load_speed():
    spec = importlib.util.spec_from_file_location("speed_benchmark", SPEED)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_collection_with_fixed_episodes_resets_every_collector_equally():
    out = load_speed().collection(100, [], rounds=1, episodes="fixed", p=0.5)
    # 50-step episodes that success never ends: one per batch for each of the four, the start-up batch left out
    assert out["episodes_ended"] == dict.fromkeys(("raw_gym", "stock_collector", "stock_collector_with_buffer",
                                                   "mixed_collector"), 2)
    assert out["batches"] == 2 and out["p"] == 0.5
    assert all(out[f"{k}_cpu_steps_per_s"] > 0 for k in out["episodes_ended"])
    assert len(out["mixed_cpu_overhead_vs_with_buffer_paired_quartiles"]) == 2


def test_collection_refuses_an_unknown_episode_mode():
    with pytest.raises(ValueError, match="episodes must be"):
        load_speed().collection(100, [], episodes="sometimes")
