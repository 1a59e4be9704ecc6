"""The MuJoCo Warp backend (``sim.physics.backend: warp``) against MuJoCo's C engine: the same actions give the same
trajectory, rewards and observations within float32's tolerance. Runs on Warp's CPU device where there is no
GPU; skips, saying why, where MuJoCo Warp is not installed or Warp has no device."""

from pathlib import Path

import numpy as np
import pytest

from deixis.errors import DeixisError
from deixis.sim import PointingVecEnv, SimConfig
from deixis.sim.demo_clips import pointing_clip

#: Tolerances for the first third of a second of PD tracking (10 control steps, 80 physics steps) and for the
#: whole second (30 steps): positions (m) and angles (rad) of qpos, the reward terms, and the observations
#: (heading-frame positions and velocities). The two agree to float32's rounding until a foot's contact starts or
#: ends a physics step apart in the two, after which they drift apart slowly. Measured on Warp's CPU device
#: (mujoco-warp 4.2.0): 3e-6, 9e-7, 7e-5 over the first 10 steps; 1e-3, 8e-4, 3e-2 over 30.
EARLY_STEPS = 10
EARLY = {"state": 1e-5, "reward": 1e-5, "obs": 5e-4}
WHOLE = {"state": 3e-3, "reward": 3e-3, "obs": 0.1}
STEPS = 30


def warp_or_skip():
    wp = pytest.importorskip("warp", reason="MuJoCo Warp is not installed (pip install 'deixis[warp]')")
    pytest.importorskip("mujoco_warp", reason="MuJoCo Warp is not installed (pip install 'deixis[warp]')")
    wp.config.quiet = True
    # Warp's own default kernel cache (the tests' private cache folder would compile every kernel each session:
    # minutes on 2 cores); compiled kernels are keyed by their source, so a stale one is never used.
    wp.config.kernel_cache_dir = str(Path.home() / ".cache" / "warp")
    wp.init()
    if not wp.get_devices():
        pytest.skip("Warp found no device to run on (neither a CUDA GPU nor its CPU device)")
    return wp


def _track(backend: str) -> dict[str, np.ndarray]:
    clips = [pointing_clip("right"), pointing_clip("left")]
    env = PointingVecEnv(4, clips, SimConfig().with_updates(mode="deepmimic", backend=backend), autoreset=False)
    obs, _ = env.reset(seed=3, options={"init": "start", "clip": np.arange(4) % 2})
    rng = np.random.default_rng(0)
    out = {"qpos": [env.physics.qpos.copy()], "obs": [obs], "reward": [], "terminated": []}
    for _ in range(STEPS):
        actions = env.reference_tracking_action() + 0.05 * rng.standard_normal((4, 28))
        obs, reward, terminated, _, info = env.step(actions.astype(np.float32))
        out["qpos"].append(env.physics.qpos.copy())
        out["obs"].append(obs)
        out["reward"].append(np.stack([reward, info["reward_imitation"], info["reward_pointing"]]))
        out["terminated"].append(terminated)
    env.close()
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.slow
def test_warp_backend_follows_the_c_engine():
    wp = warp_or_skip()
    c, warp = _track("c"), _track("warp")
    assert wp.get_device().is_cpu or wp.get_device().is_cuda
    for steps, tolerance in ((EARLY_STEPS, EARLY), (STEPS, WHOLE)):
        assert np.abs(c["qpos"][: steps + 1] - warp["qpos"][: steps + 1]).max() < tolerance["state"], steps
        assert np.abs(c["reward"][:steps] - warp["reward"][:steps]).max() < tolerance["reward"], steps
        assert np.abs(c["obs"][: steps + 1] - warp["obs"][: steps + 1]).max() < tolerance["obs"], steps
    assert not c["terminated"].any() and not warp["terminated"].any()  # tracking keeps both upright
    # ...and the character moved: agreement is not two bodies standing still.
    assert np.abs(c["qpos"][-1] - c["qpos"][0])[:, 7:].max() > 0.1


def test_warp_backend_is_a_choice_with_a_clear_error_when_missing(monkeypatch):
    import sys

    with pytest.raises(DeixisError, match="sim.physics.backend"):
        SimConfig().with_updates(backend="gpu")
    monkeypatch.setitem(sys.modules, "mujoco_warp", None)  # as if the warp extra were not installed
    with pytest.raises(DeixisError, match=r"pip install 'deixis\[warp\]'"):
        PointingVecEnv(2, [pointing_clip("right")], SimConfig().with_updates(backend="warp"))
