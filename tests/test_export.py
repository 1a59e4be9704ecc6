"""`deixis export POLICY --onnx out.onnx`: the ONNX graph gives the policy's actions (onnxruntime vs torch),
its sidecar describes the observation and the action mapping, and the command writes, refuses and fails the
way every deixis command does."""

import json

import numpy as np
import pytest

from deixis.body import humanoid
from deixis.cli import main
from deixis.export import export_onnx, sidecar_path
from deixis.rl.policy import load_policy
from deixis.sim.config import SimConfig
from deixis.sim.env import ActionMap

ort = pytest.importorskip("onnxruntime", reason="pip install 'deixis[export]' (make test installs it)")


def realistic_observations(policy, n=100, seed=0):
    """Observations around the normaliser's mean, spread by its standard deviation (a few beyond the clip)."""
    rng = np.random.default_rng(seed)
    mean, std = policy.normalizer.mean, np.sqrt(policy.normalizer.var)
    return (mean + rng.normal(size=(n, policy.obs_size)) * std * rng.uniform(0.2, 2.0, size=(n, 1))).astype(np.float32)


@pytest.mark.parametrize("name", ["amp-fr", "dm4"])
@pytest.mark.slow
def test_onnxruntime_gives_torchs_actions(name, tmp_path):
    policy = load_policy(name)
    model, sidecar = export_onnx(policy, tmp_path / f"{name}.onnx")
    obs = realistic_observations(policy)
    session = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    (inp,), (out,) = session.get_inputs(), session.get_outputs()
    assert (inp.name, inp.type, out.name) == ("obs", "tensor(float)", "action")
    actions = session.run(None, {"obs": obs})[0]
    expected = policy.act(obs)
    assert actions.shape == (100, 28) and actions.dtype == np.float32
    diff = float(np.abs(actions - expected).max())
    print(f"{name}: max |onnxruntime - torch| = {diff:.3g} over 100 observations")
    assert diff < 1e-5
    assert np.abs(actions).max() <= 1.0 and np.abs(actions).max() > 0.05  # clipped, and not all zero
    one = session.run(None, {"obs": obs[:1]})[0]  # any batch size
    np.testing.assert_allclose(one, actions[:1], atol=1e-6)


def test_sidecar_describes_observation_and_action_mapping(tmp_path):
    policy = load_policy("amp-fr")
    _, sidecar = export_onnx(policy, tmp_path / "amp.onnx")
    assert sidecar == tmp_path / "amp.onnx.json"
    info = json.loads(sidecar.read_text())
    assert info["model"] == "amp.onnx" and info["observation"]["size"] == policy.obs_size == 228
    assert {d["name"]: [d["start"], d["stop"]] for d in info["observation"]["layout"]} == policy.meta["obs_layout"]
    assert info["control"]["rate_hz"] == pytest.approx(30.0) and info["control"]["physics_timestep_s"] == pytest.approx(1 / 240)
    h = humanoid()
    joints = info["action"]["joints"]
    assert [j["name"] for j in joints] == list(h.joint_names) and info["action"]["size"] == 28
    # The documented rule, applied with the documented numbers, is the simulator's.
    actions = np.random.default_rng(1).uniform(-1.2, 1.2, size=(50, 28))
    rest, half, lo, hi, m = (np.array([j[k] for j in joints]) for k in ("rest", "half_width", "lo", "hi", "margin"))
    mine = np.clip(rest + np.clip(actions, -1, 1) * half, lo - m, hi + m)
    amap = ActionMap(SimConfig.from_dict(policy.sim_config).action_widen)
    np.testing.assert_allclose(mine, amap.to_targets(actions), atol=1e-12)
    assert info["policy"]["experiment"] == "amp-fr" and info["policy"]["samples"] == policy.meta["samples"]
    assert info["policy"]["training"]["command"].startswith("deixis train amp-fr")


def test_export_command_writes_refuses_and_fails_in_one_line(tmp_path, capsys):
    out = tmp_path / "tmp" / "x.onnx"
    assert main(["export", "dm4", "--onnx", str(out)]) == 0
    assert out.is_file() and sidecar_path(out).is_file()
    assert sorted(p.name for p in out.parent.iterdir()) == ["x.onnx", "x.onnx.json"]  # no temporary left
    assert "wrote" in capsys.readouterr().out
    before = out.read_bytes()

    assert main(["export", "amp-fr", "--onnx", str(out)]) == 2
    err = capsys.readouterr().err
    assert "exists" in err and "--force" in err and len(err.strip().splitlines()) == 1
    assert out.read_bytes() == before  # untouched

    assert main(["export", "amp-fr", "--onnx", str(out), "--force"]) == 0
    assert out.read_bytes() != before and json.loads(sidecar_path(out).read_text())["policy"]["experiment"] == "amp-fr"

    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    for bad, words in ((blocker / "x.onnx", "not a folder"), (tmp_path / "x.pt", "ending in .onnx"),
                       (tmp_path, "ending in .onnx")):
        capsys.readouterr()
        assert main(["export", "dm4", "--onnx", str(bad)]) == 2
        err = capsys.readouterr().err
        assert words in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert main(["export", "no-such-policy", "--onnx", str(tmp_path / "y.onnx")]) == 2
    assert "no such policy" in capsys.readouterr().err and not (tmp_path / "y.onnx").exists()


def test_export_without_onnxruntime_says_how_to_install(tmp_path, monkeypatch, capsys):
    import sys

    monkeypatch.setitem(sys.modules, "onnxruntime", None)  # import onnxruntime now raises ImportError
    assert main(["export", "dm4", "--onnx", str(tmp_path / "x.onnx")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "pip install 'deixis[export]'" in err
    assert not (tmp_path / "x.onnx").exists()


def test_exported_graph_drives_the_simulator_like_torch(tmp_path):
    from deixis.evaluation.protocol import policy_env, reset_at_rest

    policy = load_policy("amp-fr")
    model, _ = export_onnx(policy, tmp_path / "amp.onnx")
    session = ort.InferenceSession(str(model), providers=["CPUExecutionProvider"])
    finals = []
    for act in (policy.act, lambda obs: session.run(None, {"obs": np.asarray(obs, np.float32)})[0]):
        env = policy_env(policy, 1)
        obs, _ = reset_at_rest(env, np.array([[2.0, -0.9, 1.45]]), ["right"], np.array([3.0]))
        for _ in range(60):  # 2 s at 30 Hz
            obs, _, _, _, info = env.step(act(obs))
        finals.append((float(info["reward_pointing"][0]), np.array(env.physics.qpos[0])))
        env.close()
    (torch_reward, torch_qpos), (onnx_reward, onnx_qpos) = finals
    assert torch_reward > 0.4  # it points
    assert abs(onnx_reward - torch_reward) < 1e-3 and np.abs(onnx_qpos - torch_qpos).max() < 1e-3
