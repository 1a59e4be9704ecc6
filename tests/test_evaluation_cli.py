"""The evaluate, point and render commands (and the demo's videos) on a small policy file written here (an
untrained actor whose first action is the rest pose, plus one whose bias raises the right arm forward), what
they say under each pointing rule, and the default policy."""

import dataclasses
import json
import shutil

import numpy as np
import pytest
import torch

from deixis.body import N_JOINTS, humanoid
from deixis.cli import main
from deixis.rl.networks import Actor
from deixis.rl.normalizer import RunningNormalizer
from deixis.rl.policy import export_policy
from deixis.sim import PointingVecEnv, SimConfig


def _write_policy(path, raise_arm: bool, train_targets=()):
    config = SimConfig(mode="task")
    env = PointingVecEnv(1, None, config, autoreset=False)
    size = env.single_observation_space.shape[0]
    actor = Actor(size, N_JOINTS, [16])
    if raise_arm:  # a constant action: right shoulder flexed forward to horizontal
        h = humanoid()
        q = h.rest_pose()
        q[h.joint("right_shoulder_y")] = -np.pi / 2
        q[h.joint("right_elbow")] = 0.0
        actor.mean_net[-1].bias.data[:] = torch.as_tensor(env.action_for_pose(q[None])[0])
    export_policy(path, actor, RunningNormalizer(size), [16], "elu", "raise" if raise_arm else "rest",
                  dataclasses.asdict(config), env.layout, train_targets=[list(t) for t in train_targets])
    env.close()
    return path


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    root = tmp_path_factory.mktemp("policies")
    return _write_policy(root / "rest.pt", False), _write_policy(root / "raise.pt", True)


def test_point_reports_the_precision_of_an_arm_raised_at_the_target(policies, capsys):
    _, raise_arm = policies
    # The right arm raised forward horizontally points along +x from the shoulder: a target straight ahead
    # at wrist height is almost on the forearm's line.
    assert main(["point", "--policy", str(raise_arm), "--target", "3.0", "-0.18", "1.37", "--hand", "right",
                 "--json", "--duration", "1.5"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["hand"] == "right" and not result["fell"] and result["pointing_rule"] == "forearm"
    assert result["angle_deg_at_best"] < 15 and result["r_max"] > 0.55
    assert main(["point", "--policy", str(raise_arm), "--target", "3.0", "-0.18", "1.37", "--duration", "0.5"]) == 0
    text = capsys.readouterr().out
    assert "pointing rule: forearm (the ray elbow -> wrist)" in text and "forearm-target angle there = " in text
    assert main(["point", "--policy", str(raise_arm), "--target", "0", "0", "1"]) == 2  # inside the body
    assert "at least 0.3 m away" in capsys.readouterr().err


@pytest.mark.slow
def test_evaluate_writes_tables_and_figure_and_guards_held_out_targets(policies, synthetic_dataset, tmp_path, capsys):
    rest, raise_arm = policies
    out = tmp_path / "eval"
    assert main(["evaluate", str(rest), str(raise_arm), "--dataset", str(synthetic_dataset.root), "--out", str(out)]) == 0
    data = json.loads((out / "results.json").read_text())
    assert set(data["results"]) == {"ground truth", "rest", "raise"}
    assert data["results"]["ground truth"]["r_max"]["mean"] > data["results"]["rest"]["r_max"]["mean"]
    assert (out / "reward_curves.png").stat().st_size > 10_000 and (out / "tables.csv").is_file()
    seen = synthetic_dataset.movement_target(synthetic_dataset.movements("test")[0]).position
    guarded = _write_policy(tmp_path / "guarded.pt", False, train_targets=[seen])
    capsys.readouterr()
    assert main(["evaluate", str(guarded), "--dataset", str(synthetic_dataset.root), "--out", str(tmp_path / "g")]) == 2
    assert "--allow-train-targets" in capsys.readouterr().err and not (tmp_path / "g" / "results.json").exists()


@pytest.mark.slow
def test_two_policies_of_one_experiment_get_rows_of_their_own(policies, synthetic_dataset, tmp_path, capsys):
    rest, _ = policies
    copy = tmp_path / "rest-copy.pt"
    copy.write_bytes(rest.read_bytes())
    out = tmp_path / "eval"
    args = ["--dataset", str(synthetic_dataset.root), "--out", str(out)]
    assert main(["evaluate", str(rest), str(copy), *args]) == 0
    data = json.loads((out / "results.json").read_text())
    assert set(data["results"]) == {"ground truth", "rest [rest.pt]", "rest [rest-copy.pt]"}
    capsys.readouterr()
    assert main(["evaluate", str(rest), str(rest), *args]) == 2
    assert "given more than once" in capsys.readouterr().err


@pytest.mark.slow
def test_render_writes_a_video_and_a_strip(policies, tmp_path):
    need_offscreen_gl()
    _, raise_arm = policies
    video, strip = tmp_path / "v.mp4", tmp_path / "s.png"
    assert main(["render", str(raise_arm), "--target", "2", "-0.5", "1.4", "--out", str(video), "--strip", str(strip),
                 "--size", "160", "120", "--duration", "0.5"]) == 0
    assert video.stat().st_size > 1000 and strip.stat().st_size > 1000
    assert main(["render", str(raise_arm), "--target", "2", "-0.5", "1.4", "--out", str(tmp_path / "v.avi")]) == 2


def test_point_names_the_eye_fingertip_rule_of_a_policy_trained_under_it(eye_rule_policy, capsys):
    target = ["--target", "2.0", "-0.9", "1.45", "--duration", "0.5"]
    assert main(["point", "--policy", str(eye_rule_policy), *target]) == 0
    text = capsys.readouterr().out
    assert "pointing rule: eye-fingertip (the ray eye -> fingertip)" in text
    assert "eye-fingertip-target angle there = " in text and "forearm" not in text
    assert main(["point", "--policy", str(eye_rule_policy), *target, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["pointing_rule"] == "eye_fingertip"


def bundle(folder, monkeypatch, anywhere=None):
    """Make ``folder`` the bundled policies' folder, with copies of dm4 and dm32 (policy and summary) and, given
    a policy file ``anywhere``, that as the default's name (DEFAULT_POLICY.pt) with dm4's summary: worse than
    dm32's, so that only its name can make it the default."""
    from deixis.rl import policy as policy_module

    real = policy_module.bundled_folder()
    folder.mkdir()
    for name in ("dm4", "dm32"):
        for ext in (".pt", ".json"):
            shutil.copy(real / f"{name}{ext}", folder / f"{name}{ext}")
    if anywhere is not None:
        shutil.copy(anywhere, folder / f"{policy_module.DEFAULT_POLICY}.pt")
        shutil.copy(real / "dm4.json", folder / f"{policy_module.DEFAULT_POLICY}.json")
    monkeypatch.setattr(policy_module, "bundled_folder", lambda: folder)


def test_the_default_policy_is_anywhere_sphere_when_bundled_else_the_best_heldout_summary(tmp_path, monkeypatch):
    from deixis.rl.policy import DEFAULT_POLICY, bundled_folder, bundled_policies, default_policy_name

    real = bundled_folder()
    best = {n: json.loads((real / f"{n}.json").read_text())["heldout_r_max"][0] for n in bundled_policies()}
    assert default_policy_name() == (DEFAULT_POLICY if DEFAULT_POLICY in best else max(best, key=best.get))
    bundle(tmp_path / "without", monkeypatch)
    assert default_policy_name() == "dm32"
    bundle(tmp_path / "with", monkeypatch, anywhere=real / "dm4.pt")
    assert DEFAULT_POLICY == "anywhere-sphere" and default_policy_name() == "anywhere-sphere"


def test_every_policy_help_names_the_default():
    from deixis.commands import POLICY_HELP
    from deixis.rl.policy import DEFAULT_POLICY

    assert f"default: {DEFAULT_POLICY}" in POLICY_HELP


def need_offscreen_gl() -> None:
    pytest.importorskip("imageio_ffmpeg")
    try:
        from deixis.outputs.render import MotionRenderer

        MotionRenderer(64, 48).close()
    except Exception as err:  # no OpenGL on this machine: nothing to render with
        pytest.skip(f"no offscreen OpenGL: {err}")


@pytest.mark.slow
def test_render_without_a_policy_renders_the_default_under_its_rule(eye_rule_policy, tmp_path, monkeypatch, capsys):
    need_offscreen_gl()
    bundle(tmp_path / "bundled", monkeypatch, anywhere=eye_rule_policy)
    video = tmp_path / "v.gif"
    assert main(["render", "--target", "-1.5", "-1.0", "1.2", "--out", str(video), "--size", "64", "48",
                 "--duration", "0.4"]) == 0
    assert video.stat().st_size > 1000
    out = capsys.readouterr().out  # anywhere.pt is the eye-rule copy of dm32: the default, under its own rule
    assert "frames of dm32" in out and "eye-fingertip-target angle there" in out


@pytest.mark.slow
def test_demo_videos_show_the_front_and_the_back_target(eye_rule_policy, tmp_path, capsys):
    need_offscreen_gl()
    from deixis.commands import demo
    from deixis.rl.policy import load_policy

    assert demo.BACK_TARGET[0] < 0 and [stem for stem, _, _ in demo.VIDEOS] == ["pointing", "pointing_back"]
    written = demo.write_videos(load_policy(eye_rule_policy), tmp_path, first_stage=5, stages=6, size=(64, 48),
                                duration=0.4)
    names = ["pointing.mp4", "pointing_strip.png", "pointing_back.mp4", "pointing_back_strip.png"]
    assert [path.name for _, path in written] == names
    assert all((tmp_path / name).stat().st_size > 500 for name in names)
    out = capsys.readouterr().out
    assert "[5/6] video: dm32 pointing at (2.0, -0.9, 1.45), in front" in out
    assert "[6/6] video: dm32 pointing at (-1.5, -1.0, 1.2), behind, with the right hand" in out
    assert out.count("best eye-fingertip-target angle") == 2


def test_evaluate_kinematics_measures_a_policy_like_the_recordings(policies, synthetic_dataset, tmp_path, capsys):
    from deixis.evaluation.kinematics import METRICS

    _, raise_arm = policies
    out = tmp_path / "kinematics"
    assert main(["evaluate", str(raise_arm), "--dataset", str(synthetic_dataset.root), "--out", str(out),
                 "--kinematics"]) == 0
    printed = capsys.readouterr().out
    # strict JSON: a metric without values is null with n = 0, never NaN
    data = json.loads((out / "results.json").read_text(), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    episodes = len(synthetic_dataset.movements("test"))
    for row, rate in (("ground truth", synthetic_dataset.movement_clip(synthetic_dataset.movements("test")[0]).fps),
                      ("raise", 30.0)):
        kinematics, info = data["results"][row]["kinematics"], data["results"][row]["kinematics_info"]
        assert set(kinematics) == set(METRICS)
        assert all(set(stats) == {"mean", "sd", "median", "p90", "n"} for stats in kinematics.values())
        assert info["rate_hz"] == rate and info["episodes"] == episodes
    recorded, raised = (data["results"][row] for row in ("ground truth", "raise"))
    assert recorded["kinematics_info"]["retracted"] == episodes == recorded["kinematics"]["retraction_s"]["n"]
    assert recorded["kinematics_info"]["profile_r_of_means"] == pytest.approx(1.0)
    # the constant action raises the right arm at once and holds it: a fast stroke, never a retraction
    assert raised["kinematics_info"]["retracted"] == 0 and raised["kinematics"]["retraction_s"]["mean"] is None
    assert raised["kinematics"]["rise_time_s"]["n"] == raised["kinematics_info"]["movements_found"] > 0
    assert "no retraction in any" in printed and "paper, Table II" in printed
    assert (out / "kinematics.png").stat().st_size > 10_000 and "kinematics.md" in (out / "tables.md").read_text()
