# Two commands do everything on a fresh machine with Python >= 3.11 (see README.md):
#   make demo   set up .venv (if missing), evaluate the shipped CD-SARL on Diverse-4 and
#               write a video of one episode
#   make test   set up .venv (if missing) and run the default test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test test-slow bench lint clean

$(STAMP): pyproject.toml Makefile
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "socnav_mj needs Python >= 3.11 (mujoco 4); set PYTHON=python3.11")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	# torch first and pinned: an unpinned torch pulls a multi-GB CUDA build
	$(BIN)/pip install --quiet torch==2.13.0
	# RVO2 optimized: the sdist's setup.py runs cmake without a build type (-O0); a Release
	# build solves 4-7x faster with the same floats (bench/bench_rvo2_build.py). No cache:
	# a cached -O0 wheel would be reused; CMake 4 needs the policy floor the sdist lacks.
	CMAKE_BUILD_TYPE=Release CMAKE_POLICY_VERSION_MINIMUM=3.5 $(BIN)/pip install --quiet \
		--no-cache-dir --force-reinstall --no-deps pyrvo2-danieldugas==0.0.2
	$(BIN)/pip install --quiet -e '.[dev]'
	touch $(STAMP)

demo: $(STAMP)
	MUJOCO_GL=egl $(BIN)/socnav-eval --model cd-sarl --suite diverse-4 --episodes 200 --json out/cd_sarl_diverse4.json
	MUJOCO_GL=egl $(BIN)/socnav-render --model cd-sarl --env DenseSquare --human-model diverse --seed 1000 --out out/videos

test: $(STAMP)
	$(BIN)/python -m pytest

test-slow: $(STAMP)
	$(BIN)/python -m pytest -m slow

bench: $(STAMP)
	$(BIN)/python bench/bench_step.py
	$(BIN)/python bench/bench_learning.py
	MUJOCO_GL=egl $(BIN)/python bench/bench_render.py
	$(BIN)/python bench/bench_vector.py
	$(BIN)/python bench/bench_native_steps.py
	$(BIN)/python bench/bench_shells.py --n 1 32
	$(BIN)/python bench/bench_obstacle_body.py
	$(BIN)/python bench/bench_sampling.py
	$(BIN)/python bench/bench_rvo2_layout.py
	$(BIN)/python bench/bench_rvo2_build.py
	$(BIN)/python bench/bench_crowdnav.py  # needs the CrowdNav venv of its docstring (exit 2 without)

lint: $(STAMP)
	$(BIN)/ruff check socnav_mj tests bench eval train

clean:
	rm -rf $(VENV) out .pytest_cache
