# Quick start: `make demo` and `make test`. Both create .venv when missing and
# install the project with its test dependencies first.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp

.PHONY: demo test docs fmus bench clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/fmu-switch reproduce --out demo-out

test: $(STAMP)
	$(PY) -m pytest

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
	for f in fmus/RigidContact.fmu fmus/CompliantContact.fmu fmus/fmi3/RigidContact.fmu fmus/fmi3/CompliantContact.fmu; do \
	  $(VENV)/bin/fmpy validate $$f || exit 1; done

bench: $(STAMP)
	$(PY) bench/run_all.py

clean:
	rm -rf build .pytest_cache
