import numpy as np
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule

from torchrl_rlingua.controllers import ControllerFailure, ControllerModule
from torchrl_rlingua.envs import PANDA_ACTION_LAYOUTS, PANDA_OBSERVATION_LAYOUTS, make_panda_env


def test_named_inputs_equal_the_simulator_state():
    env = make_panda_env("PandaPush", seed=3)
    seen = {}

    def spy(gripper_position, object_position, target_position):
        seen.update(g=gripper_position.copy(), o=object_position.copy(), t=target_position.copy())
        return np.zeros(3)

    module = ControllerModule(spy, env.observation_layout, env.action_layout)
    td = env.reset()
    for _ in range(5):
        module(td.clone())
        sim = env.base_env._env.unwrapped.sim
        np.testing.assert_allclose(seen["g"], env.base_env._env.unwrapped.robot.get_ee_position(), atol=1e-5)
        np.testing.assert_allclose(seen["o"], sim.get_base_position("object"), atol=1e-5)
        np.testing.assert_allclose(seen["t"], sim.get_base_position("target"), atol=1e-5)
        td = env.step(td.set("action", env.action_spec.rand()))["next"]


def test_physical_units_are_normalized_and_clipped():
    layout = PANDA_ACTION_LAYOUTS["PandaPickAndPlace"]
    out = layout.to_normalized(np.array([0.01, -0.2, 0.05, 0.1]))
    np.testing.assert_allclose(out, [0.2, -1.0, 1.0, 0.5])
    t = layout.to_normalized(torch.tensor([[0.025, 0.0, -0.025, -0.4]]))
    torch.testing.assert_close(t, torch.tensor([[0.5, 0.0, -0.5, -1.0]]))
    with pytest.raises(ValueError, match="size 4"):
        layout.to_normalized(np.zeros(3))


def test_float64_inputs_equal_the_layout_slices_for_any_batch_and_dtype():
    layout = PANDA_OBSERVATION_LAYOUTS["PandaPush"]
    td = TensorDict(observation=torch.randn(2, 3, 18), desired_goal=torch.randn(2, 3, 3), batch_size=[2, 3])
    for dtype in (torch.float32, torch.bfloat16):
        cast = td.apply(lambda x: x.to(dtype))
        arrays = layout.extract_float64(cast)
        for name, value in layout.extract(cast).items():
            assert arrays[name].dtype == np.float64 and arrays[name].shape == (6, value.shape[-1])
            np.testing.assert_array_equal(arrays[name], value.double().reshape(6, -1).numpy())
    with pytest.raises(ValueError, match="only 2 elements"):
        layout.extract_float64(TensorDict(observation=torch.zeros(4, 2), desired_goal=torch.zeros(4, 3), batch_size=[4]))


def test_moves_the_end_effector_by_the_commanded_physical_step():
    env = make_panda_env("PandaReach", seed=0)
    module = ControllerModule(lambda gripper_position: np.array([0.02, 0.0, 0.0]),
                              env.observation_layout, env.action_layout)
    td = env.reset()
    start = td["observation"][:3].clone()
    for _ in range(5):
        td = env.step(module(td))["next"]
    moved = (td["observation"][:3] - start).numpy()
    # 5 × 0.02 m commanded; panda-gym's IK target lags, so the arm covers about 60% of it.
    assert 0.04 < moved[0] < 0.11, moved
    assert np.abs(moved[1:]).max() < 0.02


def _batch(n=4):
    layout = PANDA_OBSERVATION_LAYOUTS["PandaReach"]
    td = TensorDict(observation=torch.rand(n, 6), desired_goal=torch.rand(n, 3), batch_size=[n])
    return layout, td


def test_batched_call_matches_per_env_calls():
    layout, td = _batch(5)
    module = ControllerModule(lambda gripper_position, target_position: target_position - gripper_position,
                              layout, PANDA_ACTION_LAYOUTS["PandaReach"])
    out = module(td.clone())
    expected = ((td["desired_goal"] - td["observation"][:, :3]) / 0.05).clamp(-1, 1)
    torch.testing.assert_close(out["action"], expected)
    assert out["controller_ok"].all() and out["controller_ok"].shape == (5, 1)


@pytest.mark.parametrize("bad", ["raise", "nan", "shape"])
def test_failures_are_flagged_not_raised(bad, caplog):
    layout, td = _batch(4)

    def broken(gripper_position):
        if gripper_position[0] > 0.5 or bad == "raise":
            if bad == "raise":
                raise ZeroDivisionError("boom")
            return np.full(3, np.nan) if bad == "nan" else np.zeros(2)
        return np.zeros(3)

    module = ControllerModule(broken, layout, PANDA_ACTION_LAYOUTS["PandaReach"], max_consecutive_failures=1000)
    td["observation"][:, 0] = torch.tensor([0.9, 0.1, 0.9, 0.1])
    out = module(td.clone())
    ok = out["controller_ok"].squeeze(-1).tolist()
    assert ok == ([False] * 4 if bad == "raise" else [False, True, False, True])
    assert module.failures == ok.count(False)
    assert torch.isfinite(out["action"]).all()


def test_consecutive_failures_raise_a_named_error():
    layout, td = _batch(2)

    def always_fails(gripper_position):
        raise KeyError("no such phase")

    module = ControllerModule(always_fails, layout, PANDA_ACTION_LAYOUTS["PandaReach"], max_consecutive_failures=3)
    module(td.clone())
    module(td.clone())
    with pytest.raises(ControllerFailure, match="always_fails.*3 consecutive.*no such phase"):
        module(td.clone())


def test_missing_input_name_is_refused():
    layout, _ = _batch()
    with pytest.raises(ValueError, match="object_position"):
        ControllerModule(lambda object_position: object_position, layout, PANDA_ACTION_LAYOUTS["PandaReach"])


class Counter:
    """Stateful: counts steps since the episode started."""

    def __init__(self):
        self.t = 0

    def reset(self):
        self.t = 0

    def __call__(self, gripper_position):
        self.t += 1
        return np.array([0.01 * self.t, 0.0, 0.0])


def test_stateful_controllers_get_one_copy_per_env_and_reset_on_is_init():
    layout, td = _batch(2)
    module = ControllerModule(Counter(), layout, PANDA_ACTION_LAYOUTS["PandaReach"])
    td["is_init"] = torch.tensor([[True], [True]])
    module(td.clone())
    td["is_init"] = torch.tensor([[False], [False]])
    module(td.clone())
    td["is_init"] = torch.tensor([[True], [False]])
    out = module(td.clone())
    torch.testing.assert_close(out["action"][:, 0], torch.tensor([0.2, 0.6]))


def test_tensordict_controller():
    layout, td = _batch(3)
    net = TensorDictModule(lambda obs: torch.ones(obs.shape[0], 3) * 0.5, in_keys=["observation"], out_keys=["action"])
    module = ControllerModule(net)
    out = module(td.clone())
    torch.testing.assert_close(out["action"], torch.full((3, 3), 0.5))
    assert out["controller_ok"].all()


def test_sandboxed_controllers_pickle_for_multiprocess_collectors():
    import pickle

    from torchrl_rlingua.llm import compile_controller

    source = "import numpy as np\n\ndef controller(gripper_position, target_position):\n    return target_position - gripper_position\n"
    fn = compile_controller(source, inputs=["gripper_position", "target_position"])
    clone = pickle.loads(pickle.dumps(fn))
    layout, td = _batch(3)
    outs = [ControllerModule(f, layout, PANDA_ACTION_LAYOUTS["PandaReach"])(td.clone()) for f in (fn, clone)]
    torch.testing.assert_close(outs[0]["action"], outs[1]["action"])
    assert outs[0]["controller_ok"].all()
