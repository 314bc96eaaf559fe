# The two quick-start commands: `make demo` runs the main job, `make test` runs the test suite.
# Both create the virtual environment on first use (Python 3.11) and install the pinned dependencies.
PYTHON ?= python3.11
VENV := .venv
export MUJOCO_GL ?= egl

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --progress-bar on -e '.[test]'
	touch $@

.PHONY: demo test notebooks
demo: $(VENV)/.installed
	$(VENV)/bin/aihgm run box-door --planner efe --out runs/demo --video runs/demo/box_door.mp4

test: $(VENV)/.installed
	$(VENV)/bin/python -m pytest -q -n 2

notebooks: $(VENV)/.installed  # the tutorials in JupyterLab (the optional extra `notebooks`)
	$(VENV)/bin/pip install --progress-bar on -e '.[test,notebooks]'
	$(VENV)/bin/jupyter lab tutorials/ $(if $(filter 0,$(shell id -u)),--allow-root)
