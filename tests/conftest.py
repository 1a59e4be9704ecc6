import os
import tempfile

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

try:
    from hypothesis import HealthCheck, settings
except ImportError:  # no dev extra: only tests/test_fuzz_contract.py needs it
    settings = None
if settings is not None:
    # The fuzz suite (tests/test_fuzz_contract.py): CI's profile is fixed-seed and fits its time;
    # `--hypothesis-profile deep` draws over ten times as many probes, at random.
    _FUZZ = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture,
                                                       HealthCheck.data_too_large, HealthCheck.filter_too_much])
    settings.register_profile("ci", max_examples=40, derandomize=True, database=None, print_blob=True, **_FUZZ)
    settings.register_profile("deep", max_examples=500, **_FUZZ)
    settings.load_profile("ci")


def pytest_collection_modifyitems(config, items):
    # The README's table checks evaluate every bundled policy (minutes); that file stays as it is, so it is
    # marked here. The other slow tests carry @pytest.mark.slow themselves (`pytest -m "not slow"` skips them).
    for item in items:
        if item.path.name == "test_readme_tables.py":
            item.add_marker(pytest.mark.slow)


def pytest_configure(config):
    # Tests never read or write the user's dataset cache: the default dataset, if a test asks for it,
    # is copied from the shipped one into a private cache for this session.
    os.environ.pop("DEIXIS_DATA", None)
    os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="deixis-test-cache-")


@pytest.fixture(scope="session")
def synthetic_dataset(tmp_path_factory):
    """A copy of the shipped seed-0 synthetic dataset (what ``deixis`` opens by default), made once per session
    so that no test can write into the package. Tests must not modify it (copy it first)."""
    import shutil

    from deixis.dataset import Dataset
    from deixis.default_data import shipped_dataset_path

    root = tmp_path_factory.getbasetemp() / "shipped-seed0"
    if not (root / "dataset.json").is_file():
        shutil.copytree(shipped_dataset_path(), root)
    return Dataset.open(root)


@pytest.fixture(scope="session")
def generated_dataset(tmp_path_factory):
    """The seed-0 synthetic dataset as the generator makes it on this machine (slow: for the generator's tests)."""
    from deixis.synth import generate_dataset

    return generate_dataset(tmp_path_factory.getbasetemp() / "generated-seed0", seed=0, progress=False)


@pytest.fixture(scope="session")
def eye_rule_policy(tmp_path_factory):
    """A copy of bundled dm32 whose file says it trained under the eye-fingertip rule. The rule changes only the
    reward, not the observations, so the copy runs as dm32 does; what it shows is which rule it is measured,
    labelled and drawn under."""
    import torch

    from deixis.rl.policy import bundled_folder

    state = torch.load(bundled_folder() / "dm32.pt", map_location="cpu", weights_only=True)
    state["meta"]["sim_config"]["pointing_rule"] = "eye_fingertip"
    path = tmp_path_factory.mktemp("eye-rule") / "dm32-eye.pt"
    torch.save(state, path)
    return path


def pytest_collection_modifyitems(config, items):
    # The fast pins of the published numbers run first (tests marked ``pinned``): a changed formula then fails
    # the suite within its first minute, not after the slow end-to-end tests.
    items[:] = [i for i in items if i.get_closest_marker("pinned")] + [
        i for i in items if not i.get_closest_marker("pinned")]
