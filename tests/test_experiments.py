"""Experiment configs: the bundled files load and say what the paper's experiments say; errors name the key."""

import re

import pytest

from deixis.errors import DeixisError
from deixis.experiments import Experiment, experiment_names, load_experiment


def test_bundled_experiments_match_the_paper():
    assert {"dm4", "dm16", "dm32", "dm16-wr", "amp-fr", "quick"} <= set(experiment_names())
    for name, clips in (("dm4", "dm4"), ("dm16", "dm16"), ("dm32", "dm32")):
        exp = load_experiment(name)
        assert exp.sim.mode == "deepmimic" and exp.sim.w_task == 0.0 and exp.data.selection == clips
    wr = load_experiment("dm16-wr")
    assert (wr.sim.w_imitation, wr.sim.w_task, wr.data.selection) == (0.7, 0.3, "dm16")
    amp = load_experiment("amp_fr")  # underscore spelling works too
    assert amp.uses_amp and (amp.sim.w_imitation, amp.sim.w_task) == (0.5, 0.5) and amp.data.selection == "amp_fr"
    assert amp.amp.hidden == [1024, 512] and amp.amp.gradient_penalty == 10.0
    dm32 = load_experiment("dm32")
    assert dm32.ppo.actor_hidden == [512, 256] and dm32.ppo.activation == "elu"
    # The DM configs depart from the prototype's std 0.05 / Adam 3e-4, which did not learn here (README, "Training").
    for name in ("dm4", "dm16", "dm32", "dm16-wr"):
        ppo = load_experiment(name).ppo
        assert ppo.learning_rate == 1e-4 and ppo.init_std == 0.2 and not ppo.learn_std and ppo.desired_kl is None
    # Every experiment runs on the default physics: 1/240 s steps, 8 per 30 Hz control step.
    assert all(load_experiment(n).sim.control_dt == pytest.approx(1 / 30) for n in experiment_names())
    assert dm32.sim.timestep == pytest.approx(1 / 240) and dm32.sim.substeps == 8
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
    assert exp.uses_amp and exp.data.selection == "amp_fr" and sim.pointing_rule == "forearm"
    assert sim.context_objects == 4 and sim.context_viewpoint == "facing"
    assert (sim.target_source, sim.rsi_probability, sim.hand) == ("space", 0.5, "side")
    assert (sim.w_imitation, sim.w_task, sim.w_legibility) == (0.5, 0.25, 0.25)
    assert sim.w_tracking == 0.25  # DeepMimic's imitation reward on the clips' own targets (docs/design.md D29)


def test_train_help_names_every_bundled_experiment(capsys):
    from deixis.cli import main

    with pytest.raises(SystemExit):
        main(["train", "--help"])
    text = " ".join(capsys.readouterr().out.split()).replace("- ", "-")  # argparse may wrap after a hyphen
    for name in experiment_names():
        assert name in text


def test_amp_fr_coarse_is_amp_fr_on_the_coarser_step_with_unclamped_damping():
    base, coarse = load_experiment("amp-fr").to_dict(), load_experiment("amp-fr-coarse").to_dict()
    differ = {k for k, v in base["sim"].items() if coarse["sim"][k] != v}
    assert differ == {"timestep", "substeps", "pd_unclamped_damping"}
    assert coarse["sim"]["timestep"] * coarse["sim"]["substeps"] == pytest.approx(1 / 30)
    assert coarse["sim"]["pd_unclamped_damping"] == 0.5
    assert {k: v for k, v in coarse.items() if k not in ("name", "description", "sim")} == \
        {k: v for k, v in base.items() if k not in ("name", "description", "sim")}


def test_amp_fr_fast_is_amp_fr_coarse_with_a_smaller_discriminator_and_fewer_ppo_epochs():
    coarse, fast = load_experiment("amp-fr-coarse").to_dict(), load_experiment("amp-fr-fast").to_dict()
    changed = {(section, k) for section in ("data", "sim", "ppo", "amp", "train")
               for k, v in coarse[section].items() if fast[section][k] != v}
    assert changed == {("ppo", "epochs"), ("amp", "hidden")}
    assert fast["ppo"]["epochs"] == 3 and fast["amp"]["hidden"] == [512, 256]
