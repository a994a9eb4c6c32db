# fluidplan: every target sets up its own virtual environment on first use.
# A fresh machine needs only Python >= 3.10 with pip and venv.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
PY     := $(BIN)/python
PIP    := $(PY) -m pip --disable-pip-version-check -q
DEMO_OUT ?= out/demo

.PHONY: help test test-all lint demo bench figures clean

help:
	@echo "make test     install into $(VENV) and run the test suite"
	@echo "make demo     install and plan the bundled demo scenario into $(DEMO_OUT)/"
	@echo "make lint     ruff over the package and tests"
	@echo "make bench    benchmarks against peers (pyamg, scipy, scikit-fmm); writes BENCHMARKS.md"
	@echo "make figures  regenerate the seed-style figures into docs/figures/"
	@echo "make gif      redraw the README animations docs/demo.gif and docs/ros.gif"
	@echo "make test-all the suite including slow tests (large maps, long fuzz runs)"

$(PY):
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed: pyproject.toml | $(PY)
	$(PIP) install -e '.[dev]'
	@touch $@

$(VENV)/.installed-bench: pyproject.toml $(VENV)/.installed
	$(PIP) install -e '.[dev,bench]'
	@touch $@

test: $(VENV)/.installed
	HYPOTHESIS_PROFILE=ci $(PY) -m pytest -q -m "not slow"

test-all: $(VENV)/.installed
	$(PY) -m pytest -q

lint: $(VENV)/.installed
	$(BIN)/ruff check fluidplan tests

demo: $(VENV)/.installed
	$(BIN)/fluidplan run configs/demo.yaml -o $(DEMO_OUT)
	@echo "demo outputs in $(DEMO_OUT)/: potential.npz paths.csv summary.csv overlay.png"

# docs/demo.gif and docs/ros.gif, the README's animations: every robot of the demo and of
# the ROS scenario moving by paths.csv's time
.PHONY: gif
gif: demo
	$(BIN)/fluidplan render $(DEMO_OUT)/potential.npz --paths $(DEMO_OUT)/paths.csv \
	    -s configs/demo.yaml -o docs/demo.gif
	$(BIN)/fluidplan run configs/ros.yaml -o out/ros -q
	$(BIN)/fluidplan render out/ros/potential.npz --paths out/ros/paths.csv \
	    -s configs/ros.yaml -o docs/ros.gif

bench: $(VENV)/.installed-bench
	$(BIN)/fluidplan bench all --markdown BENCHMARKS.md

figures: $(VENV)/.installed
	$(PY) docs/figures/build.py docs/figures

clean:
	rm -rf out .pytest_cache
