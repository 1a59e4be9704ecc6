"""`deixis export POLICY --onnx out.onnx`: the ONNX graph gives the policy's actions (onnxruntime vs torch),
its sidecar describes the observation and the action mapping, and the command writes, refuses and fails the
way every deixis command does."""

import json

import numpy as np
import pytest

from deixis.body import humanoid
from deixis.cli import main
from deixis.outputs.export import export_onnx, sidecar_path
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
    amap = ActionMap(SimConfig.from_stored(policy.sim_config).physics.action_widen)
    np.testing.assert_allclose(mine, amap.to_targets(actions), atol=1e-12)
    assert info["policy"]["experiment"] == "amp-fr" and info["policy"]["samples"] == policy.meta["samples"]
    assert info["policy"]["training"]["command"].startswith("deixis train amp-fr")


def test_export_command_writes_refuses_and_fails_in_one_line(tmp_path, capsys):
    out = tmp_path / "tmp" / "x.onnx"
    assert main(["export", "dm4", "--onnx", str(out)]) == 0
    assert out.is_file() and sidecar_path(out).is_file()
    assert sorted(p.name for p in out.parent.iterdir()) == ["x.onnx", "x.onnx.json", "x.state.onnx", "x.xml"]  # no temporary left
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


# ----- the bundle: the state graph, the MJCF, and a controller without deixis ---------------------------
BLOCKER = """
import importlib.abc, sys

class Blocked(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("torch", "deixis"):
            raise ImportError(f"{name} is blocked: this run must not need it")
        return None

sys.meta_path.insert(0, Blocked())
"""


@pytest.fixture(scope="module")
def anywhere_bundle(tmp_path_factory):
    policy = load_policy("anywhere")
    model, sidecar = export_onnx(policy, tmp_path_factory.mktemp("bundle") / "anywhere.onnx")
    return policy, model, sidecar


def state_graph_follows_the_env(policy, sidecar, steps=30):
    """Run the env with the torch policy; at every step the state graph, fed MuJoCo's state, must build the env's
    observation and give the policy's action. Returns the worst differences (obs, action)."""
    from deixis.evaluation.protocol import policy_env, reset_at_rest

    info = json.loads(sidecar.read_text())
    session = ort.InferenceSession(str(sidecar.parent / info["bundle"]["state_graph"]),
                                   providers=["CPUExecutionProvider"])
    names = [i.name for i in session.get_inputs()]
    assert names == list(info["state_graph"]["inputs"])
    env = policy_env(policy, 2)
    context = np.array([[[2.0, -0.5, 1.4], [1.5, 0.3, 1.0]]] * 2) if env.n_context else None
    obs, _ = reset_at_rest(env, np.array([[2.0, -0.9, 1.45], [1.2, 1.1, 0.9]]), ["right", "left"],
                           np.array([1.0, 1.0]), context=context)
    worst_obs = worst_action = 0.0
    try:
        for k in range(steps):
            phys = env.physics
            feeds = {"qpos": np.array(phys.qpos), "qvel": np.array(phys.qvel), "target": env.target,
                     "hand": np.eye(2)[env.hand], "phase": np.minimum(k * env.control_dt / 1.0, 1.0) * np.ones((2, 1)),
                     "context": env.context if env.n_context else None,
                     "context_mask": env.context_mask.astype(float) if env.n_context else None,
                     "withdrawn": (~env.target_present()).astype(float)[:, None],
                     "tempo": np.stack([env.rise, env.stroke_clock()], axis=1)}
            action, built = session.run(None, {n: np.asarray(feeds[n], np.float64) for n in names})
            worst_obs = max(worst_obs, float(np.abs(built - obs).max()))
            expected = policy.act(obs)
            worst_action = max(worst_action, float(np.abs(action - expected).max()))
            obs, *_ = env.step(expected)
    finally:
        env.close()
    return worst_obs, worst_action


def test_the_state_graph_builds_the_observation(anywhere_bundle):
    policy, _, sidecar = anywhere_bundle
    obs, action = state_graph_follows_the_env(policy, sidecar)
    print(f"anywhere: state graph vs env: obs {obs:.2g}, action {action:.2g}")
    assert obs < 1e-5 and action < 1e-4


@pytest.mark.parametrize("name", ["context", "dm4"])  # distractor slots and the forearm aim; the phase input
def test_the_state_graph_takes_distractors_and_phase(name, tmp_path):
    policy = load_policy(name)
    _, sidecar = export_onnx(policy, tmp_path / f"{name}.onnx")
    inputs = json.loads(sidecar.read_text())["state_graph"]["inputs"]
    assert ("context" in inputs) == (name == "context") and ("phase" in inputs) == (name == "dm4")
    obs, action = state_graph_follows_the_env(policy, sidecar, steps=10)
    assert obs < 1e-5 and action < 1e-4


def test_the_state_graph_takes_the_withdrawal_and_the_tempo(tmp_path):
    """A policy told its target's withdrawal and its tempo (a tiny one, trained here): the state graph takes both."""
    from test_rl_trainer import checked_trainer, tiny

    from deixis.experiments import Experiment

    d = tiny("amp", 2).to_dict()
    d["sim"]["observation"] = {"observe_withdrawal": True, "observe_tempo": True, "tempo_scale": 3.0,
                               "withdrawn_cue": 5.0}
    d["sim"]["reward"] = {"w_tempo": 0.5}
    checked_trainer(Experiment.from_dict(d), tmp_path / "run").train()
    policy = load_policy(tmp_path / "run" / "policy.pt")
    assert list(policy.obs_layout)[-2:] == ["target_withdrawn", "tempo"]
    _, sidecar = export_onnx(policy, tmp_path / "told.onnx")
    assert list(json.loads(sidecar.read_text())["state_graph"]["inputs"])[-2:] == ["withdrawn", "tempo"]
    obs, action = state_graph_follows_the_env(policy, sidecar, steps=10)
    assert obs < 1e-5 and action < 1e-4


def test_the_bundles_mjcf_is_the_trained_physics(anywhere_bundle, tmp_path):
    import mujoco

    from deixis.outputs.export import trained_mjcf
    from deixis.sim.physics import build_model

    policy, _, sidecar = anywhere_bundle
    info = json.loads(sidecar.read_text())
    config = SimConfig.from_stored(policy.sim_config)
    written = mujoco.MjModel.from_xml_path(str(sidecar.parent / info["bundle"]["mjcf"]))
    for fraction in (config.physics.pd_unclamped_damping, 0.4):  # the policy's own, and a share of damping moved
        case = config.with_updates(pd_unclamped_damping=fraction)
        ours = build_model(case.physics.timestep, case.physics.pd_unclamped_damping)
        theirs = written if fraction == config.physics.pd_unclamped_damping else mujoco.MjModel.from_xml_string(trained_mjcf(case))
        assert theirs.opt.timestep == ours.opt.timestep
        for field in ("dof_damping", "actuator_biasprm", "actuator_gainprm", "body_pos", "jnt_range", "body_mass"):
            # The policy's own MJCF is the asset's text (exact); with damping moved, MjSpec writes 6 digits.
            rtol = 1e-12 if theirs is written else 1e-5
            np.testing.assert_allclose(getattr(theirs, field), getattr(ours, field), rtol=rtol, atol=1e-9, err_msg=field)


def test_the_example_drives_the_character_without_torch_or_deixis(anywhere_bundle, tmp_path):
    """examples/drive_onnx.py, run where torch and deixis cannot be imported, points as `deixis generate` does."""
    import os
    import subprocess
    import sys
    from pathlib import Path

    from deixis.body import humanoid
    from deixis.outputs.gestures import Request, generate

    policy, _, sidecar = anywhere_bundle
    blocker = tmp_path / "blocker"
    blocker.mkdir()
    (blocker / "sitecustomize.py").write_text(BLOCKER)
    env = dict(os.environ, PYTHONPATH=str(blocker))
    for module in ("torch", "deixis"):
        probe = subprocess.run([sys.executable, "-c", f"import {module}"], env=env, capture_output=True, text=True)
        assert probe.returncode != 0 and "is blocked" in probe.stderr, probe.stderr
    script = Path(__file__).resolve().parent.parent / "examples" / "drive_onnx.py"
    assert len(script.read_text().splitlines()) <= 70
    target, out = (2.0, -0.9, 1.45), tmp_path / "tip.npy"
    run = subprocess.run([sys.executable, str(script), str(sidecar), "--target", *map(str, target), "--seconds", "2.4",
                          "--out", str(out)], env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    theirs = np.load(out)
    [ours] = generate(policy, [Request("ref", np.array(target), "right")], 2.4)
    expected = ours.clip.fk().site_pos[:, humanoid().site("right_fingertip")]
    assert theirs.shape == expected.shape == (73, 3)
    gap = float(np.linalg.norm(theirs - expected, axis=1).max())
    print(f"example vs deixis generate: fingertip paths apart by at most {gap:.2g} m")
    assert gap <= 0.005 and np.linalg.norm(theirs[-1] - theirs[0]) > 0.3  # the same path, and it moved
