# forceest — the two commands of the README are `make repro` and `make test`.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.forceest-installed

.PHONY: setup repro test test-fast lint bench smoke paper clean calibrate

setup: $(STAMP)

# uv installs the hash-locked set (~20 s against ~2 min for pip); /opt/wheels holds the CPU torch wheel on this
# project's machines (elsewhere: see environment/README.md). --compile-bytecode: uv, unlike pip, writes no bytecode
# by default, and where PYTHONDONTWRITEBYTECODE is set (this project's machines, CI) Python never caches any, so
# every stage, worker and dvc process would compile every module it imports again (benchmarks/startup.py)
FIND_LINKS := $(if $(wildcard /opt/wheels),--find-links /opt/wheels,)

$(STAMP): environment/requirements.lock environment/bootstrap.lock pyproject.toml
	@python3 -c 'import sys; want = open("environment/python-version").read().strip(); \
	  have = "%d.%d" % sys.version_info[:2]; \
	  sys.exit(0 if want.startswith(have + ".") else "setup: CPython %s is recorded (environment/python-version), this is %s" % (want, have))'
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q --require-hashes -r environment/bootstrap.lock
	$(VENV)/bin/uv pip install -q --python $(PY) --compile-bytecode --require-hashes $(FIND_LINKS) -r environment/requirements.lock
	$(VENV)/bin/uv pip install -q --python $(PY) --no-deps -e .
	$(PY) -m compileall -q src  # the package's own bytecode (git and DVC ignore __pycache__)
	$(PY) -m ipykernel install --sys-prefix --name python3 >/dev/null
	touch $@

## Fresh clone → every result and the book (dvc repro on the committed defaults).
## As many stages at once as cores (JOBS=n to choose; `dvc repro` alone gives the same outputs and dvc.lock, one
## stage at a time): src/forceest/app/repro.py starts each with `dvc repro --single-item` once what it needs is done.
JOBS ?=
repro: setup
	test -d .dvc || $(VENV)/bin/dvc init -q --no-scm
	PATH=$(abspath $(VENV))/bin:$$PATH $(PY) -m forceest.app.repro $(if $(JOBS),-j $(JOBS),)
	@# DVC tracks the book's manifest, not its HTML (which names the commit): rebuild a deleted HTML
	test -f book/_build/html/index.html || PATH=$(abspath $(VENV))/bin:$$PATH $(VENV)/bin/dvc repro --force --single-item book

## Fresh clone → all tests, the end-to-end smoke pipeline and the browser check included (two pytest-xdist
## workers, one test file each at a time: the end-to-end file runs beside the unit tests).
test: setup
	$(VENV)/bin/lint-imports --no-cache
	PATH=$(abspath $(VENV))/bin:$$PATH $(PY) -m pytest -q -n 2 --dist loadfile

## Unit tests only (no pipeline, no book).
test-fast: setup
	$(PY) -m pytest -q -m "not slow"

lint: setup
	$(VENV)/bin/ruff check src tests benchmarks
	$(VENV)/bin/lint-imports --no-cache

bench: setup
	$(PY) benchmarks/run.py

## Re-run the simulator's calibration (Optuna CMA-ES, two workers, ~2 h on two cores): rewrites
## src/forceest/base/calibration.json and the calibrated values of params.yaml; `make repro` then re-checks it.
calibrate: setup
	rm -f params/calibration.journal
	$(PY) -m forceest.app.calibrate run --workers 2 --storage params/calibration.journal

clean:
	rm -rf data models results book/_build book/generated
