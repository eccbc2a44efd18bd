"""The collector and losses composed with stock TorchRL: a Trainer, and DDPGLoss + ImitationLoss."""
import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def compose():
    spec = importlib.util.spec_from_file_location("compose_with_torchrl", ROOT / "examples" / "compose_with_torchrl.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_stock_trainer_trains_td3bc(compose):
    assert compose.train_with_stock_trainer(frames=1200, batch_size=64, hidden=(64, 64)) >= 0.7


def test_ddpg_with_imitation_trains(compose):
    assert compose.train_ddpg_with_imitation(frames=800, batch_size=64, hidden=(64, 64)) >= 0.7
