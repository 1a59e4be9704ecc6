"""Experiment configs: bundled files and ablations resolve as before, bases compose, errors name the key."""

import json
import re
import warnings
from pathlib import Path

import pytest
import yaml

from deixis.errors import DeixisError, DeprecatedKeyWarning
from deixis.evaluation import protocol
from deixis.sim.config import CONTROL_HZ, SimConfig, recorded
from deixis.experiments import ALIASES, Experiment, experiment_names, load_experiment

ROOT = Path(__file__).resolve().parents[1]
ABLATIONS = ROOT / "configs" / "ablations"
PACKAGE = ROOT / "src" / "deixis" / "experiments"
# Every experiment's resolved config as it was before the files gained base: keys (generated once from main), in
# that day's flat format with its old key names: each is read as a stored config is (Experiment.from_dict, old
# names silently renamed), and the file must resolve to the same experiment.
SNAPSHOT = json.loads((Path(__file__).parent / "experiments_resolved.json").read_text())
SECTIONS = ("data", "sim", "ppo", "amp", "train")


def resolved(exp: Experiment) -> dict:
    return json.loads(json.dumps(exp.to_dict()))  # tuples as lists, as in the snapshot


def as_before(config: dict) -> dict:
    """The snapshot's config as today's experiment (its old key names read as a policy file's are)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a stored config is renamed silently
        return resolved(Experiment.from_dict(config, "snapshot", note_old_keys=False))


def test_every_bundled_experiment_resolves_exactly_as_before():
    assert sorted(SNAPSHOT["bundled"]) == experiment_names()
    for name, config in SNAPSHOT["bundled"].items():
        assert resolved(load_experiment(name)) == as_before(config), name


def test_every_ablation_resolves_exactly_as_before():
    assert sorted(p.stem for p in ABLATIONS.glob("*.yaml")) == sorted(SNAPSHOT["ablations"])
    for name, config in SNAPSHOT["ablations"].items():
        assert resolved(load_experiment(ABLATIONS / f"{name}.yaml")) == as_before(config), name


def test_the_snapshots_old_reward_keys_mean_what_they_meant():
    """w_imitation weighed the style reward in amp mode and DeepMimic's imitation reward in deepmimic mode."""
    amp, dm = (recorded(as_before(SNAPSHOT["bundled"][name])["sim"]) for name in ("amp-fr", "dm16-wr"))
    old_amp, old_dm = SNAPSHOT["bundled"]["amp-fr"]["sim"], SNAPSHOT["bundled"]["dm16-wr"]["sim"]
    assert (amp["w_style"], amp["w_tracking"]) == (old_amp["w_imitation"], old_amp["w_tracking"]) == (0.5, 0.0)
    assert dm["w_tracking"] == old_dm["w_imitation"] == 0.7
    added_since = {"w_rest": None, "observer_combine": "mean", "withdrawn_cue": 1.0, "rest_fine_scale": None,
                   "target_elevation_deg": [], "rise_s": [0.5, 1.5], "w_tempo": 0.0, "tempo_sd_deg": 10.0,
                   "observe_tempo": False, "tempo_scale": 1.0, "w_hold": 0.0, "hold_sd_deg": 5.0,
                   "hold_speed_sd": 0.05, "hold_stillness": "wrist",
                   "hold_ray_rate_sd_deg": 3.0, "condition_on_target": False}  # fields the snapshot predates, at their defaults
    assert {k: v for k, v in amp.items() if k not in ("w_style", "w_tracking")} == {
        **{k: v for k, v in old_amp.items() if k not in ("w_imitation", "w_tracking")}, **added_since}  # only moved


def test_an_old_key_in_a_yaml_file_is_read_with_one_note_naming_the_new_one(tmp_path):
    (tmp_path / "old.yaml").write_text("base: amp-fr\nsim:\n  w_imitation: 0.4\n")  # over a base that has w_style
    (tmp_path / "dm.yaml").write_text("base: dm32\nsim:\n  w_imitation: 0.6\n")
    with pytest.warns(DeprecatedKeyWarning) as notes:
        old, dm = load_experiment(tmp_path / "old.yaml"), load_experiment(tmp_path / "dm.yaml")
    assert [str(n.message) for n in notes] == [
        f"{tmp_path / 'old.yaml'}: sim.w_imitation is read as sim.reward.w_style; rename it (the old form is deprecated)",
        f"{tmp_path / 'dm.yaml'}: sim.w_imitation is read as sim.reward.w_tracking; rename it (the old form is deprecated)"]
    assert old.sim == load_experiment("amp-fr").sim.with_updates(w_style=0.4)
    assert dm.sim == load_experiment("dm32").sim.with_updates(w_tracking=0.6)


def test_a_flat_sim_section_is_read_in_its_sections_with_one_note(tmp_path):
    """The old form (every field at the top of sim:) means what it meant, nested; a policy file's is silent."""
    (tmp_path / "flat.yaml").write_text("base: dm32\nsim:\n  w_task: 0.2\n  rsi_probability: 0.5\n  nthread: 1\n"
                                        "  observe_aim: true\n")
    with pytest.warns(DeprecatedKeyWarning) as notes:
        flat = load_experiment(tmp_path / "flat.yaml")
    assert [str(n.message) for n in notes] == [
        f"{tmp_path / 'flat.yaml'}: sim keys given flat are read in their sections (w_task -> reward.w_task, "
        "rsi_probability -> episode.rsi_probability, nthread -> physics.nthread, ...); nest them (the old form is "
        "deprecated)"]
    nested = {"reward": {"w_task": 0.2}, "episode": {"rsi_probability": 0.5}, "physics": {"nthread": 1},
              "observation": {"observe_aim": True}}
    assert flat.sim == load_experiment("dm32").sim.with_updates(**nested)
    assert flat.sim == SimConfig.from_stored({**recorded(load_experiment("dm32").sim.to_dict()), "w_task": 0.2,
                                              "rsi_probability": 0.5, "nthread": 1, "observe_aim": True})


@pytest.mark.parametrize("path", sorted(ABLATIONS.glob("*.yaml")) + sorted(PACKAGE.glob("*.yaml")),
                         ids=lambda p: p.stem)
def test_a_file_with_a_base_states_exactly_what_differs_from_it(path):
    raw = yaml.safe_load(path.read_text())
    if "base" not in raw:
        assert path.parent == PACKAGE, "an ablation is a diff of its base"
        return
    base = load_experiment(path.parent / raw["base"] if raw["base"].endswith(".yaml") else raw["base"]).to_dict()
    exp = load_experiment(path).to_dict()
    stated = {(section, key) for section in SECTIONS for key in leaves(raw.get(section) or {})}
    differ = {(section, key) for section in SECTIONS for key, value in leaves(exp[section]).items()
              if value != leaves(base[section])[key]}
    assert differ == stated


def leaves(d: dict, prefix: str = "") -> dict:
    """A section's settings by dotted key (the sim section nests one level deeper: reward.w_task)."""
    out = {}
    for key, value in d.items():
        if isinstance(value, dict):
            out.update(leaves(value, f"{prefix}{key}."))
        else:
            out[prefix + key] = value
    return out


def test_an_alias_is_its_bundled_experiment_under_the_name_it_was_trained_as():
    for alias, bundled in ALIASES.items():
        a, b = load_experiment(alias), load_experiment(bundled)
        assert a.name == alias and b.name == bundled
        assert (a.data, a.sim, a.ppo, a.amp, a.train) == (b.data, b.sim, b.ppo, b.amp, b.train)


def test_a_base_merges_section_by_section_and_the_name_is_the_files(tmp_path):
    (tmp_path / "mid.yaml").write_text("base: dm32\ndescription: mid\nsim:\n  reward:\n    w_task: 0.2\nppo:\n  epochs: 3\n")
    (tmp_path / "top.yaml").write_text("base: mid.yaml\nsim:\nppo:\n  actor_hidden: [64]\n")  # sim: empty
    top, dm32 = load_experiment(tmp_path / "top.yaml"), load_experiment("dm32")
    assert (top.name, top.description) == ("top", "")
    assert top.sim == dm32.sim.with_updates(w_task=0.2)
    assert (top.ppo.epochs, top.ppo.actor_hidden, top.ppo.critic_hidden) == (3, [64], dm32.ppo.critic_hidden)
    assert (top.data, top.amp, top.train) == (dm32.data, dm32.amp, dm32.train)


@pytest.mark.parametrize("files, message", [
    ({"a.yaml": "base: b.yaml\n", "b.yaml": "base: a.yaml\n"}, "a.yaml: base cycle a -> b -> a; remove one of"),
    ({"a.yaml": "base: nowhere.yaml\n"}, "a.yaml: base: experiment file"),
    ({"a.yaml": "base: dm64\n"}, "a.yaml: base: unknown experiment 'dm64'; bundled: amp-fr"),
    ({"a.yaml": "base: [dm32]\n"}, "a.yaml: base must be a bundled experiment's name or a YAML path"),
    ({"a.yaml": "base: b.yaml\n", "b.yaml": "ppo:\n  epoch: 3\n"}, "b.yaml: unknown key ppo.epoch; allowed:"),
    ({"a.yaml": "base: dm32\nbsae: dm4\n"}, "a.yaml: unknown key 'bsae'; allowed top-level keys: base, name"),
])
def test_base_errors_name_the_file_in_one_line(tmp_path, files, message):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    with pytest.raises(DeixisError, match=re.escape(message)) as err:
        load_experiment(tmp_path / "a.yaml")
    assert "\n" not in str(err.value)


def test_an_ablation_asked_for_by_name_is_pointed_to_its_path(monkeypatch):
    monkeypatch.chdir(ROOT)
    hint = "it is an ablation: give its path, configs/ablations/amp-fr-fast.yaml"
    with pytest.raises(DeixisError, match=re.escape(hint)):
        load_experiment("amp-fr-fast")


def test_bundled_experiments_match_the_paper():
    assert {"dm4", "dm16", "dm32", "dm16-wr", "amp-fr", "quick"} <= set(experiment_names())
    for name, clips in (("dm4", "dm4"), ("dm16", "dm16"), ("dm32", "dm32")):
        exp = load_experiment(name)
        assert exp.sim.mode == "deepmimic" and exp.sim.reward.w_task == 0.0 and exp.data.selection == clips
    wr = load_experiment("dm16-wr")
    assert (wr.sim.reward.w_tracking, wr.sim.reward.w_task, wr.data.selection) == (0.7, 0.3, "dm16")
    amp = load_experiment("amp_fr")  # underscore spelling works too
    assert amp.name == "amp-fr"
    assert amp.uses_amp and (amp.sim.reward.w_style, amp.sim.reward.w_task, amp.sim.tracking_weight) == (0.5, 0.5, 0.0) and amp.data.selection == "amp_fr"
    assert amp.amp.hidden == [1024, 512] and amp.amp.gradient_penalty == 10.0
    dm32 = load_experiment("dm32")
    assert dm32.ppo.actor_hidden == [512, 256] and dm32.ppo.activation == "elu"
    # The DM configs depart from the prototype's std 0.05 / Adam 3e-4, which did not learn here (docs/training.md "Training").
    for name in ("dm4", "dm16", "dm32", "dm16-wr"):
        ppo = load_experiment(name).ppo
        assert ppo.learning_rate == 1e-4 and ppo.init_std == 0.2 and not ppo.learn_std and ppo.desired_kl is None
    # Every experiment runs on the default physics: 1/240 s steps, 8 per control step, at the one control rate
    # that evaluation, generated motion and exports read (deixis.sim.config.CONTROL_HZ).
    assert CONTROL_HZ == 30.0 and protocol.CONTROL_HZ is CONTROL_HZ
    assert all(load_experiment(n).sim.control_dt == 1 / CONTROL_HZ for n in experiment_names())
    assert dm32.sim.physics.timestep == pytest.approx(1 / 240) and dm32.sim.physics.substeps == 8
    assert dm32.train.num_envs == 64 and dm32.train.total_samples == 3_000_000


@pytest.mark.parametrize("config, message", [
    ({"trian": {}}, "unknown key 'trian'; allowed top-level keys"),
    ({"ppo": {"learning_rat": 1e-3}}, "unknown key ppo.learning_rat; allowed: actor_hidden"),
    ({"ppo": {"learning_rate": "fast"}}, "ppo.learning_rate must be a finite number > 0, got the text 'fast'"),
    ({"ppo": {"actor_hidden": [512, -1]}}, "ppo.actor_hidden"),
    ({"ppo": {"activation": "gelu"}}, "ppo.activation must be one of"),
    ({"sim": {"mode": "mimic"}}, "mode must be one of"),
    ({"sim": {"substep": 8}}, "unknown key"),
    ({"train": {"num_envs": 0}}, "train.num_envs must be a whole number >= 1, got 0"),
    ({"train": {"update_threads": -1}}, "train.update_threads must be a whole number in [0, 256], got -1"),
    ({"data": {"source": "web"}}, "data.source must be one of"),
    ({"amp": []}, "section 'amp' must be a mapping"),
])
def test_config_errors_name_the_key_and_what_is_allowed(config, message):
    with pytest.raises(DeixisError, match=re.escape(message)):
        Experiment.from_dict(config, "test.yaml")


def test_yaml_file_errors(tmp_path):
    with pytest.raises(DeixisError, match="unknown experiment 'dm64'; bundled: amp-fr"):
        load_experiment("dm64")
    bad = tmp_path / "bad.yaml"
    bad.write_text("ppo: [unclosed\n")
    with pytest.raises(DeixisError, match=r"bad.yaml: line \d+, column \d+: not valid YAML"):
        load_experiment(bad)
    good = tmp_path / "mine.yaml"
    good.write_text("train:\n  total_samples: 1_000\n")
    exp = load_experiment(good)
    assert exp.name == "mine" and exp.train.total_samples == 1000
    with pytest.raises(DeixisError, match="does not exist"):
        load_experiment(tmp_path / "missing.yaml")


def test_the_context_experiment_trains_among_distractors_from_rest_over_the_front_region():
    exp = load_experiment("context")
    sim = exp.sim
    assert exp.uses_amp and exp.data.selection == "amp_fr" and sim.reward.pointing_rule == "forearm"
    assert sim.context.context_objects == 4 and sim.context.context_viewpoint == "facing"
    assert (sim.goal.target_source, sim.episode.rsi_probability, sim.goal.hand) == ("space", 0.5, "side")
    assert (sim.reward.w_style, sim.reward.w_task, sim.reward.w_legibility) == (0.5, 0.25, 0.25)
    assert sim.reward.w_tracking == 0.25  # DeepMimic's imitation reward on the clips' own targets (docs/design.md D29)


def test_train_help_names_every_bundled_experiment_and_alias(capsys):
    from deixis.cli import main

    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = " ".join(capsys.readouterr().out.split()).replace("- ", "-")  # argparse may wrap after a hyphen
    for name in [*experiment_names(), *ALIASES]:
        assert name in text
    assert "configs/ablations" in text


def test_the_cli_prints_an_old_keys_note_in_one_line(tmp_path):
    import subprocess
    import sys

    from contract import src_env

    (tmp_path / "old.yaml").write_text("base: amp-fr\nsim:\n  w_imitation: 0.4\ntrain:\n  num_envs: 0\n")
    done = subprocess.run([sys.executable, "-m", "deixis.cli", "train", str(tmp_path / "old.yaml"), "--out",
                           str(tmp_path / "run")], env=src_env(), capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and not (tmp_path / "run").exists()
    assert done.stderr.splitlines() == [
        f"deixis: warning: {tmp_path / 'old.yaml'}: sim.w_imitation is read as sim.reward.w_style; rename it (the old form "
        "is deprecated)",
        f"deixis: error: {tmp_path / 'old.yaml'}: train.num_envs must be a whole number >= 1, got 0"]
