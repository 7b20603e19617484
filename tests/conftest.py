"""Test set-up: headless rendering before anything imports MuJoCo; hypothesis profiles."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from hypothesis import HealthCheck, settings

import mjlumen  # noqa: F401  (registers the environments)

# Property tests (tests/test_properties.py) scale their examples from the profile's max_examples: a few
# hundred in all by default (make test), thousands with HYPOTHESIS_PROFILE=thorough (make test-slow).
# Derandomised and without an example database by default, so CI runs are reproducible and leave no files;
# the thorough profile draws new examples every run and prints a reproduction blob for any failure.
_COMMON = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow], "print_blob": True}
settings.register_profile("default", max_examples=20, derandomize=True, database=None, **_COMMON)
settings.register_profile("thorough", max_examples=250, database=None, **_COMMON)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


def pytest_configure(config):
    config.addinivalue_line("markers", "properties: hypothesis property tests (thorough under make test-slow)")
