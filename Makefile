# imitlab: two commands.
#   make lab   - set up .venv and start JupyterLab on 127.0.0.1 (token auth) in notebooks/
#   make test  - set up .venv and run every test: unit, notebooks (nbval), browser
# For teachers (docs/teaching.md):
#   make teacher - the nbgrader course in teacher/: source/ with solutions, release/ for learners
#   make app     - notebooks 00, 08 and 09 as app pages (Voila, code hidden) on 127.0.0.1
VENV      ?= .venv
PYTHON    ?= python3
PY        := $(VENV)/bin/python
STAMP     := $(VENV)/.imitlab-installed
LAB_PORT  ?= 8888
APP_PORT  ?= 8866
TEACHER_DIR ?= teacher
APP_DIR   ?= build/app
# CI and containers run as root; Jupyter refuses that unless told.
ALLOW_ROOT := $(if $(filter 0,$(shell id -u)),--allow-root,)
# Notebooks run the real thing by default; `make test` shrinks their work (fast mode).
IMITLAB_FAST ?= 1
# Test workers (pytest-xdist): one per core on the 2-core machines we test on.  A file stays on one
# worker, and files start in their order (the browser tests, the longest, first).
TEST_JOBS ?= 2

.PHONY: lab test setup lint bench clean teacher app

setup: $(STAMP)

# --no-compile: Python compiles what it imports on first use, a small part of what pip would compile.
# mediapipe (the video extra) is installed with --no-deps: its metadata asks for jax, sounddevice and
# opencv-contrib-python, which its pose models do not use (environment.txt); pip skips it on Python 3.13.
NO_DEPS   := mediapipe
$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	grep -v -E '^($(NO_DEPS))==' environment.txt > $(VENV)/requirements.txt
	$(PY) -m pip install --quiet --no-compile -r $(VENV)/requirements.txt
	grep -E '^($(NO_DEPS))==' environment.txt > $(VENV)/requirements-no-deps.txt
	$(PY) -m pip install --quiet --no-compile --no-deps -r $(VENV)/requirements-no-deps.txt
	$(PY) -m pip install --quiet --no-deps -e .
	# the teacher's tools stay out of the learners' JupyterLab (make lab is as it was): their extensions off
	$(VENV)/bin/jupyter labextension disable --level=sys_prefix @jupyter/nbgrader \
		@voila-dashboards/jupyterlab-preview @jupyter-notebook/lab-extension >/dev/null 2>&1
	$(VENV)/bin/jupyter server extension disable --sys-prefix $(addprefix nbgrader.server_extensions.,\
		formgrader validate_assignment assignment_list course_list) >/dev/null 2>&1
	touch $(STAMP)

lab: setup
	@echo "Starting JupyterLab on 127.0.0.1:$(LAB_PORT); open the http://127.0.0.1:... URL it prints (with its token)."
	$(VENV)/bin/jupyter lab --no-browser --ServerApp.ip=127.0.0.1 --ServerApp.port=$(LAB_PORT) \
		--ServerApp.port_retries=0 --ServerApp.root_dir=notebooks $(ALLOW_ROOT)

test: setup
	IMITLAB_FAST=$(IMITLAB_FAST) $(PY) -m pytest --nbval-lax --nbval-current-env -q -n $(TEST_JOBS) --dist loadfile --no-loadscope-reorder

teacher: setup
	$(PY) -m imitlab.course teacher --out $(TEACHER_DIR)

# The viewer's 3D view is live when the browser runs on this machine; STATIC=1 embeds snapshots instead.
app: setup
	$(PY) -m imitlab.course app --out $(APP_DIR)
	@echo "Serving $(APP_DIR) on http://127.0.0.1:$(APP_PORT)/ (Voila: outputs and widgets, no code)."
	$(if $(STATIC),IMITLAB_VIEWER_STATIC=1) $(VENV)/bin/voila $(APP_DIR) --no-browser --Voila.ip=127.0.0.1 \
		--port=$(APP_PORT) --Voila.port_retries=0 --strip_sources=True

lint: setup
	$(VENV)/bin/ruff check imitlab tests benchmarks

# pydmps is the DMP benchmark's reference: installed here only, never a dependency of imitlab.
bench: setup
	$(PY) -m pip install --quiet pydmps==0.2
	$(PY) -m benchmarks

clean:
	rm -rf $(VENV) build *.egg-info
