"""The collector and losses composed with stock TorchRL: a Trainer, and DDPGLoss + ImitationLoss."""
import pytest
from conftest import load_repo_script


@pytest.fixture(scope="module")
def compose():
    return load_repo_script("examples/compose_with_torchrl.py")


def test_stock_trainer_trains_td3bc(compose):
    assert compose.train_with_stock_trainer(frames=1200, batch_size=64, hidden=(64, 64)) >= 0.7


def test_ddpg_with_imitation_trains(compose):
    assert compose.train_ddpg_with_imitation(frames=1200, batch_size=64, hidden=(64, 64)) >= 0.7
