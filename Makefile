# One entry point: every target creates (once) and reuses the virtualenv in .venv,
# installing everything from the package registries.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: run test test-prerequisites test-deps lint docs bench bags clean

# Python caches the bytecode of what it imports (__pycache__), once, for every later process: PYTHONDONTWRITEBYTECODE
# (set on this machine and CI) is not passed to what make runs, or every node would compile numpy and rclpy again
# at each start (0.8 s of CPU against 0.4 s). Lazily, only what is imported: compiling the whole venv up front
# (uv --compile-bytecode) took 41 s of CPU, most of it for packages no process imports twice.
unexport PYTHONDONTWRITEBYTECODE

# uv installs the same packages as pip (the same `pip freeze`) in about a third of pip's time on a fresh machine.
# The venv is made without pip (ensurepip takes 6 s) and uv put in by the interpreter's own pip if it has one
# (`pip --python`), else by an ensurepip'ed one; uv then adds pip, so that the venv has it either way.
$(STAMP): pyproject.toml
	$(PYTHON) -m venv --without-pip $(VENV)
	$(PYTHON) -m pip --python $(BIN)/python install --quiet "uv>=0.8,<1" \
	  || { $(BIN)/python -m ensurepip --default-pip && $(BIN)/python -m pip install --quiet "uv>=0.8,<1"; }
	$(BIN)/uv pip install --python $(BIN)/python --quiet pip -e ".[interfaces,docs,test]"
	touch $(STAMP)

# Our message package (ament_cmake + rosidl), built into the venv with cmake from the ROS wheels:
# ros_pkgs/rz_interfaces/venv_build.py says how. Rebuilt when a source changes.
IFACE_DIR := ros_pkgs/rz_interfaces
IFACE     := $(VENV)/.rz_interfaces
$(IFACE): $(STAMP) $(IFACE_DIR)/CMakeLists.txt $(IFACE_DIR)/package.xml $(wildcard $(IFACE_DIR)/msg/*.msg)
	$(BIN)/python $(IFACE_DIR)/venv_build.py --force
	touch $(IFACE)

run: $(IFACE)
	$(BIN)/rz graph --mode active --duration 20

# The prerequisites first, side by side (make -j: pip and npm, then ruff, mypy, the docs and the message
# package build), then the tests in two steps (tests/README.md): every test but the realtime ones on three
# workers (the simulated graphs run in lockstep, so a busy core only slows them down, and one test's waits
# are another's CPU), then the realtime ones, whose behaviour is real time itself, on three workers (they
# mostly wait on the wall clock, and assert bounds generous enough for a loaded machine). pytest lists the
# slowest tests (addopts); PYTEST_ARGS adds options to both steps.
PYTEST_ARGS ?=
test: test-prerequisites
	$(BIN)/python -m pytest -n 3 --dist loadscope --no-loadscope-reorder -m "not realtime" $(PYTEST_ARGS)
	$(BIN)/python -m pytest -n 3 --dist load -m realtime $(PYTEST_ARGS)

test-prerequisites:
	$(MAKE) --jobs=4 --output-sync=target lint docs test-deps $(IFACE)

# What the tests need beyond Python: Foxglove's own protocol client and ROS 2 decoders from npm
# (tests/js/package.json, pinned by its package-lock.json; needs node and npm), and a real browser
# for the report (Debian's chromium and chromium-driver, installed with apt-get only when missing;
# as root, as CI runs, or through sudo). Quick when everything is there.
JS_DIR := tests/js
test-deps: $(JS_DIR)/node_modules/.installed
	@command -v chromium >/dev/null && command -v chromedriver >/dev/null || { \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update && $$SUDO apt-get install -y --no-install-recommends chromium chromium-driver; }

$(JS_DIR)/node_modules/.installed: $(JS_DIR)/package.json $(JS_DIR)/package-lock.json
	cd $(JS_DIR) && npm ci --no-audit --no-fund
	touch $@

# The docs site (docs/, mkdocs.yml) into build/site; --strict: a broken link or anchor, or a docstring
# the API reference cannot read, fails the build.
# No --quiet: it hides the warnings that --strict counts, and the build then passes with a broken anchor.
MKDOCS_FLAGS := --strict
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build $(MKDOCS_FLAGS)

lint: $(STAMP)
	$(BIN)/ruff check ros_pkgs sim_publisher tests bench
	$(BIN)/mypy

# Benchmarks (not part of the tests): accuracy grid, simulation and analysis throughput, latency.
# Prints the table, writes bench/results/<UTC time>.json, folds its figures into the committed
# bench/results/latest.json and renders docs/performance.md's tables from it; about 48 min on 2 cores.
bench: $(IFACE)
	$(BIN)/python -m bench.run

clean:
	rm -rf $(VENV) build install log

# The sample bags in bags/samples/: 10 s on Norfolk sandy loam at 40 km/h: one corner passive and active,
# and four corners passive on the vehicle streams (in lockstep, so that no sample is lost on a busy machine).
bags: $(IFACE)
	rm -rf bags/samples/passive bags/samples/active bags/samples/vehicle
	$(BIN)/rz graph --mode passive --duration 10 --bag bags/samples/passive
	$(BIN)/rz graph --mode active --duration 10 --bag bags/samples/active --params bags/ideal_actuator.yaml
	$(BIN)/rz graph --mode passive --duration 10 --corners fl,fr,rl,rr --streams vehicle --lockstep \
		--bag bags/samples/vehicle
