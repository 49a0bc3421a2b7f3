# omnihoming — everything installs from nothing but Python >= 3.11 and pip.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: install test test-fast wheel-check demo fuzz bench figures clean

install: $(STAMP)

# setuptools says "Editable installation ... Please be careful with folders in your working directory"
# for every editable install of a package mapped from a subdirectory (host/, firmware/), through
# pip's --quiet: nothing to act on, so it is not shown (tests/test_product_wheel.py checks).
$(STAMP): pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	PYTHONWARNINGS="ignore:Editable installation" $(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

# The whole suite, firmware tests under the real MicroPython unix port included; then the wheel
# as a user installs it (a minute: a fresh venv gets every pinned dependency, so it is not a test).
test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q
	$(MAKE) wheel-check

# The edit-run loop: the suite without the tests marked slow (@pytest.mark.slow: each takes a second
# or more, most start a board or a `homing` process), under a minute on 2 cores. Not a substitute for
# `make test` before landing.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q -m "not slow"

# The same suite beside four busy loops (two per core on the project's 2-core machine): the tests
# hold on a loaded machine (tools/load_trials.py; it stops the loops when the suite ends).
test-loaded: $(STAMP)
	$(BIN)/python tools/load_trials.py --hogs 4 --only test --test 1

# A built wheel, installed with its dependencies into a fresh venv, runs `homing demo`.
wheel-check: $(STAMP)
	sh tools/wheel_check.sh $(BIN)/python

demo: $(STAMP)
	$(BIN)/homing demo

# Long fuzz campaigns (opt-in); a bounded run of each is part of `make test`: the host's link
# decoder under atheris, then the real firmware on the unix port under hostile input.
FUZZ_RUNS ?= 1000000
BOARD_FUZZ_RUNS ?= 100000
fuzz: $(STAMP)
	$(BIN)/python tools/fuzz_run.py --runs $(FUZZ_RUNS)
	$(BIN)/python tools/fuzz_board.py --runs $(BOARD_FUZZ_RUNS)

bench: $(STAMP)
	$(BIN)/homing bench

# The figures the docs cite, from one bench run: its report to docs/figures.json (with the machine,
# its load and the date), then every figure the docs and comments cite rewritten from it
# (tests/test_bench_figures.py checks they agree). A default run: 1.5-2.5 minutes on 2 cores.
figures: $(STAMP)
	$(BIN)/homing bench --write-figures docs/figures.json
	$(BIN)/python -m omnihoming.bench.figures --update .

clean:
	rm -rf $(VENV) build *.egg-info host/*.egg-info .pytest_cache
