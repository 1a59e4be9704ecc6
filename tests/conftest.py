import os
import tempfile

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")


def pytest_configure(config):
    # Tests never read or write the user's dataset cache: the default dataset, if a test asks for it,
    # is generated into a private cache for this session.
    os.environ.pop("DEIXIS_DATA", None)
    os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="deixis-test-cache-")


@pytest.fixture(scope="session")
def synthetic_dataset(tmp_path_factory):
    """The seed-0 synthetic dataset, generated once per session. Tests must not modify it (copy it first)."""
    from deixis.dataset import Dataset
    from deixis.synth import generate_dataset

    root = tmp_path_factory.getbasetemp() / "synthetic-seed0"
    return Dataset.open(root) if (root / "dataset.json").is_file() else generate_dataset(root, seed=0, progress=False)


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
