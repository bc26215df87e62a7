# muster: `make demo` and `make test` work on a fresh machine with only Python.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
PYTEST_ARGS ?=

.PHONY: demo test install lint clean bench-quality

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# Reinstall when the project metadata changes; editable so the tree is what runs.
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test,solve]'
	touch $(STAMP)

install: $(STAMP)

# Ctrl-C stops the demo: `muster up` exits 130 then, which is no failure here (the trap keeps
# the recipe's shell alive to say so; the mission not achieved is still exit 1, an error).
demo: $(STAMP)
	@echo "muster is in $(BIN): \`source $(BIN)/activate\` for the tour of README.md"
	trap : INT; $(BIN)/muster up missions/warehouse.toml --robots 8 --speed 10 || [ $$? -eq 130 ]

test: $(STAMP)
	$(BIN)/python -m pytest $(PYTEST_ARGS)

lint: $(STAMP)
	$(BIN)/python -m compileall -q protocol missions agent world monitor muster

bench-quality: $(STAMP)
	$(BIN)/muster bench quality --suite j30 --json runs/bench-quality.json

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis runs
	find . -name __pycache__ -type d -prune -exec rm -rf {} +
