# Everything runs from the project's own virtual environment in .venv.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# the compiled kernels in numba's cache (~/.cache/locoman, see planner/kernel_cache.py), made
# again when a source of the packages that hold kernels changes
WARM := $(VENV)/.kernels-warm
KERNEL_SOURCES := $(shell find planner models controllers sim -name '*.py' 2>/dev/null)

.PHONY: venv install system-deps demo screenshots test test-slow lint bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,bench,ray]'
	touch $(STAMP)

venv: $(STAMP)

$(WARM): $(STAMP) $(KERNEL_SOURCES)
	$(VENV)/bin/locoman warmup
	touch $(WARM)

# the environment and the kernels compiled: the first `locoman plan` only loads them
install: $(WARM)

# System libraries for MuJoCo's offscreen renderer (--video and its tests): EGL (Mesa, no
# GPU needed), OSMesa as fallback. Installed with apt-get where they are missing (root).
# (grep -c reads all of ldconfig's output: grep -q would stop early and, under pipefail,
# report the SIGPIPE of ldconfig as a failure)
system-deps:
	@if command -v apt-get >/dev/null && ! (ldconfig -p | grep -c 'libEGL_mesa\|libOSMesa' >/dev/null); then \
		apt-get update -qq && \
		apt-get install -y -qq --no-install-recommends libegl1 libegl-mesa0 libgl1 libosmesa6; \
	fi

# The parallel run also leaves a video (MuJoCo offscreen rendering: libegl1 or libosmesa6).
DEMO_RRDS := logs/mm_table_grasp-0.rrd logs/mm_table_grasp-0-sequential.rrd

demo: install
	$(VENV)/bin/locoman run mm_table_grasp --seed 0 --mode parallel \
		--video logs/mm_table_grasp-0.mp4
	$(VENV)/bin/locoman run mm_table_grasp --seed 0 --mode sequential \
		--rrd logs/mm_table_grasp-0-sequential.rrd

# The Rerun viewer on each demo recording, headless (Xvfb, software Vulkan), with the file's
# blueprint, saved as PNG beside it. Needs: apt-get install xvfb mesa-vulkan-drivers xauth
# (and ffmpeg, with which the viewer decodes the H.264 video). Not part of CI.
screenshots: $(STAMP)
	@for rrd in $(DEMO_RRDS); do \
		test -f $$rrd || { echo "$$rrd missing: run make demo first"; exit 2; }; \
		xvfb-run -a -s "-screen 0 1600x1000x24" $(VENV)/bin/rerun $$rrd \
			--window-size 1600x1000 --screenshot-to $${rrd%.rrd}.png >/dev/null 2>&1 \
			|| { echo "screenshot of $$rrd failed"; exit 1; }; \
		echo "$${rrd%.rrd}.png"; \
	done

test: install
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q

test-slow: install
	$(PY) -m pytest -q -m slow

lint: $(STAMP)
	$(VENV)/bin/ruff check .

bench: install
	$(PY) benchmarks/planner_speed.py
	$(PY) benchmarks/planner_vs_ompl.py
	$(PY) benchmarks/sim_speed.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .numba_cache "$${XDG_CACHE_HOME:-$$HOME/.cache}/locoman"
