# mjlumen: every target bootstraps .venv from a clean clone.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
# The torch build to install before stable-baselines3 (the `train` extra). On the reference machine
# torch==2.13.0 is a CPU wheel on local disk; elsewhere set e.g. TORCH_SPEC="torch --index-url https://download.pytorch.org/whl/cpu".
TORCH_SPEC ?= torch==2.13.0
export MUJOCO_GL ?= egl

.PHONY: demo test test-slow lint assets bench clean venv train-deps

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	# torch first, from TORCH_SPEC: stable-baselines3 (in the train extra) would otherwise pull a CUDA build.
	$(PIP) install -q $(TORCH_SPEC)
	$(PIP) install -q -e ".[dev]"
	touch $@

venv: $(VENV)/.installed

train-deps: $(VENV)/.installed

demo: $(VENV)/.installed
	$(PY) -m train.demo --out runs/demo

test: $(VENV)/.installed
	$(PY) -m pytest -q

# The slow checks, and the property tests with thousands of examples (tests/conftest.py's profiles).
test-slow: $(VENV)/.installed
	HYPOTHESIS_PROFILE=thorough $(PY) -m pytest -q -m "slow or properties"

lint: $(VENV)/.installed
	$(VENV)/bin/ruff check mjlumen tests train

assets: $(VENV)/.installed
	$(PY) -m train.export_assets

bench: $(VENV)/.installed
	$(PY) -m train.bench_env

clean:
	rm -rf $(VENV) runs .pytest_cache
