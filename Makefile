# Two commands set everything up on a fresh machine with Python 3.11 and make:
#   make demo   create .venv, install, run the default mission and print its summary
#   make test   create or reuse .venv, install with the test extras, run the whole suite
#   (both compile the simulation's per-step modules again once one of them has been edited: setup.py)
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
INSTALLED := $(VENV)/.installed
COMPILED := $(VENV)/.compiled
# the folders of the per-step modules that installing compiles (STEP_MODULES in setup.py)
STEP_SOURCES := sim/world.py sim/drivers/arm.py $(wildcard sim/crops/*.py sim/grippers/*.py sim/tactile/*.py)
DEMO_TREE ?= strawberry

.PHONY: demo test install compile clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# torch first, pinned: the CPU build on this machine's disk. A looser requirement pulls a CUDA build.
$(INSTALLED): $(BIN)/python pyproject.toml setup.py setup.cfg examples/custom_leaf/pyproject.toml
	$(BIN)/pip install --quiet torch==2.13.0
	HARVEST_BT_PURE_PYTHON=1 $(BIN)/pip install --quiet -e '.[test]' -e ./examples/custom_leaf   # compiled next
	touch $@

install: $(INSTALLED)

# compile the step modules; an edited one runs from its source until this runs again (harvest_bt/compiled.py)
$(COMPILED): $(INSTALLED) $(STEP_SOURCES)
	$(BIN)/pip install --quiet --no-deps -e .
	touch $@

compile: $(COMPILED)

demo: $(COMPILED)
	$(BIN)/harvest-bt run $(DEMO_TREE)

test: $(COMPILED)
	$(BIN)/python -m pytest -q

clean:
	rm -rf $(VENV) build *.egg-info harvest_bt/compiled_sources.json
	find harvest_bt behaviours robots sim trees -name "*.so" -delete
