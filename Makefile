# Two commands do everything on a fresh Debian 12 / Python 3.11 machine:
#   make demo   - the main job
#   make test   - ruff, every unit test, the integration tests and the install-layout check
# Both share `make build`: .venv (pinned requirements) + colcon build into install/, and
# .venv/bin/jumper (the commander CLI on PATH after `source .venv/bin/activate`).
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
PACKAGES := $(wildcard src/*/package.xml)
JUMPER := $(VENV)/bin/jumper
SOURCES := $(shell find src -name '*.py' -o -name '*.yaml' -o -name '*.xml' -o -name '*.cfg' | grep -v '/test/')

.PHONY: build demo test lint bench clean

$(STAMP): requirements.txt requirements-dev.txt
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# the byte-compile on every core: pip's own compiles one file after another (29 s of a
	# 50 s install on the 2-core machine; compileall -j 0: 12 s)
	$(PY) -m pip install --quiet --no-compile -r requirements-dev.txt
	$(PY) -m compileall -q -j 0 "$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')" > /dev/null
	@touch $@

install/.built: $(STAMP) $(SOURCES)
	source $(VENV)/bin/activate && colcon --log-base build/log build --base-paths src \
	    --build-base build --install-base install --event-handlers console_direct- \
	    2>&1 | tail -n 3
	# the compiled kernels (numba: the PRB batch, the beam core) into the JIT cache outside
	# the trees (~/.cache/jumper/numba or $$NUMBA_CACHE_DIR), for the installed tree and for
	# the source tree the unit tests import (numba keys its cache by the source's path): no
	# run pays the cold compile. The two trees compile at once (~40 s of CPU each when cold)
	source $(VENV)/bin/activate && source install/setup.bash && \
	    warm='$(PY) -m jumper_sim_node.models.prb.batch && $(PY) -m jumper_sim_node.models.beam.warm' && \
	    { bash -c "$$warm" & installed=$$!; } && \
	    PYTHONPATH=src/jumper_description:src/jumper_actuation:src/jumper_sim_node:$$PYTHONPATH \
	        bash -c "$$warm" && wait $$installed
	@touch $@

# .venv/bin/jumper: this workspace's environment (install/setup.sh), then the console script
# colcon installed (what `ros2 run jumper_actuation jumper` runs); rewritten when it names
# another workspace (a venv shared by several checkouts)
build: install/.built
	@printf '%s\n' '#!/bin/sh' \
	    '# jumper: the commander CLI of the workspace $(CURDIR) (written by make build)' \
	    'COLCON_CURRENT_PREFIX="$(CURDIR)/install"' \
	    '. "$(CURDIR)/install/setup.sh"' \
	    'exec "$(CURDIR)/install/jumper_actuation/lib/jumper_actuation/jumper" "$$@"' \
	    > $(JUMPER).tmp && chmod +x $(JUMPER).tmp
	@if cmp -s $(JUMPER).tmp $(JUMPER); then rm $(JUMPER).tmp; \
	    else mv $(JUMPER).tmp $(JUMPER) && echo "installed $(JUMPER)"; fi

demo: build
	source $(VENV)/bin/activate && source install/setup.bash && \
	    $(PY) scripts/demo.py

# Two pytest workers (pytest-xdist): one test session ran 11.3 min at ~1 core of CPU (the
# graph tests wait on their node processes), two ran 6.8 min on the 2-core machine. Each
# worker is its own session: its own DDS domain (tests/graph.py session_domain_id) and
# fixtures; a file's tests run on one worker in their order (--dist loadfile: test_cli's
# module graph carries its state from test to test). `make test TEST_WORKERS=0` runs one
# session in this process.
TEST_WORKERS ?= 2

test: build lint
	source $(VENV)/bin/activate && source install/setup.bash && \
	    $(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests bench scripts

bench: build
	source $(VENV)/bin/activate && source install/setup.bash && \
	    for b in bench/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf build install log
