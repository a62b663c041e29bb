# Two front doors: `make demo` runs the main job on the default scenario,
# `make test` runs the test suite. Both create .venv and install what they need.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench lock clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q -c constraints.txt --upgrade pip
	$(BIN)/pip install -q -c constraints.txt -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/pamarm run scenarios/reach_tracked.toml

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

# Refresh constraints.txt: resolve pyproject.toml's ranges anew in a scratch venv and pin
# what the resolver picked (then run make test before committing the new lock).
lock:
	rm -rf .lock-venv
	$(PYTHON) -m venv .lock-venv
	.lock-venv/bin/pip install -q --upgrade pip
	.lock-venv/bin/pip install -q ".[test]"
	.lock-venv/bin/pip freeze --all --exclude-editable | grep -v -e '^pamarm' > constraints.txt
	rm -rf .lock-venv

clean:
	rm -rf $(VENV) fmu/build results
