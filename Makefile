# Quick start: `make demo` and `make test`. Both create .venv when missing and
# install the project with its test dependencies first.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: demo test docs fmus bench clean modelica-venv modelica-fmus

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# The Modelica -> FMU exporter's own environment: the PyPI front end `modelica` needs
# Python >= 3.12 (the package itself stays on >= 3.10). pyenv's 3.12.1 if there, else any
# python3.12 / python3.13 on the PATH; without one the export tests skip, saying so.
MODELICA_VENV  := .venv-modelica
MODELICA_STAMP := $(MODELICA_VENV)/.installed-stamp
$(MODELICA_STAMP): modelica/exporter/requirements.txt
	@py=""; \
	for c in "env PYENV_VERSION=3.12.1 python3.12" python3.12 "env PYENV_VERSION=3.13.0 python3.13" python3.13; do \
	  if $$c -c 'import sys; assert sys.version_info >= (3, 12)' 2>/dev/null; then \
	    py=$$($$c -c 'import sys; print(sys.executable)'); break; fi; done; \
	if [ -z "$$py" ]; then echo "modelica-venv: no python3.12 or python3.13 found; the Modelica export tests will skip"; exit 0; fi; \
	set -e; test -x $(MODELICA_VENV)/bin/python || $$py -m venv $(MODELICA_VENV); \
	$(MODELICA_VENV)/bin/python -m pip install --quiet -r modelica/exporter/requirements.txt; \
	touch $(MODELICA_STAMP)

modelica-venv: $(MODELICA_STAMP)

# The plants exported from their Modelica sources (fmu-switch export-fmu), each validated.
MODELICA_FMUS := RigidContact CompliantContact HuntCrossleyContact FrictionContact \
                 CompliantHuntCrossleyContact CompliantFrictionContact
modelica-fmus: $(STAMP) $(MODELICA_STAMP)
	for m in $(MODELICA_FMUS); do \
	  $(VENV)/bin/fmu-switch export-fmu Plants.$$m --out build/modelica-fmus/$$m.fmu || exit 1; \
	  $(VENV)/bin/fmpy validate build/modelica-fmus/$$m.fmu || exit 1; done

demo: $(STAMP)
	$(VENV)/bin/fmu-switch reproduce --out demo-out

# Two pytest processes (pytest-xdist), one test file each at a time: the files that build
# into build/ (fuzz, sanitizers) keep their folder to themselves. TEST_WORKERS=0: one process.
TEST_WORKERS ?= 2
test: $(STAMP) $(MODELICA_STAMP)
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile

# The documentation site in build/docs/html (open index.html). Executes the
# notebooks and the paper's reproduction afresh (-E); warnings are errors, every link
# inside the site is checked (docs/_ext/fmu_switch_docs.py).
DOCS_STAMP := $(VENV)/.docs-stamp
$(DOCS_STAMP): pyproject.toml $(STAMP)
	$(PY) -m pip install --quiet -e '.[docs]'
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	$(PY) -m sphinx -E -W --keep-going -b html -d build/docs/doctrees docs build/docs/html
	@echo "site: build/docs/html/index.html"

# Rebuild the reference FMUs from their C sources (needs cmake and a C compiler):
# pack them in build/fmus/, then copy them to the committed package data.
fmus: $(STAMP)
	cmake -S fmus -B build/fmus -DCMAKE_BUILD_TYPE=Release
	cmake --build build/fmus --parallel 2
	cmake --build build/fmus --target copy_fmus
	for f in fmus/RigidContact.fmu fmus/CompliantContact.fmu fmus/PlanarArm.fmu fmus/fmi3/RigidContact.fmu fmus/fmi3/CompliantContact.fmu fmus/fmi3/PlanarArm.fmu; do \
	  $(VENV)/bin/fmpy validate $$f || exit 1; done

bench: $(STAMP)
	$(PY) bench/run_all.py

clean:
	rm -rf build .pytest_cache
