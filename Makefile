# Two commands set everything up on a fresh machine with Python 3.11 and make:
#   make demo   create .venv, install, run the default mission and print its summary
#   make test   create or reuse .venv, install with the test extras, run the whole suite
#   make compile  compile the simulation's per-step modules again after editing them (setup.py)
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
INSTALLED := $(VENV)/.installed
DEMO_TREE ?= strawberry

.PHONY: demo test install compile clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# torch first, pinned: the CPU build on this machine's disk. A looser requirement pulls a CUDA build.
$(INSTALLED): $(BIN)/python pyproject.toml setup.py setup.cfg examples/custom_leaf/pyproject.toml
	$(BIN)/pip install --quiet torch==2.13.0
	$(BIN)/pip install --quiet -e '.[test]' -e ./examples/custom_leaf
	touch $@

install: $(INSTALLED)

# an edited step module runs from its source until this compiles it again (harvest_bt/compiled.py)
compile: $(INSTALLED)
	$(BIN)/pip install --quiet --no-deps -e .

demo: $(INSTALLED)
	$(BIN)/harvest-bt run $(DEMO_TREE)

test: $(INSTALLED)
	$(BIN)/python -m pytest -q

clean:
	rm -rf $(VENV) build *.egg-info harvest_bt/compiled_sources.json
	find harvest_bt behaviours robots sim trees -name "*.so" -delete
