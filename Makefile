# The first two targets are the README's first two commands.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test bench lint clean

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# The demo: a qgdm serve replica on a free loopback port (embedded Zenoh peer), a short
# benchmark of every scenario through it (QGDM-G, a classical game, a baseline), the table.
DEMO_OUT     := results/demo
DEMO_METHODS := qgdm-g,cg-ms,cor-mp

demo: $(STAMP)
	rm -rf $(DEMO_OUT)
	$(VENV)/bin/qgdm-bench run --serve --scenario all --method $(DEMO_METHODS) \
		--episodes 6 --seed 0 --workers 2 --lockstep 3 --out $(DEMO_OUT)
	$(VENV)/bin/qgdm-bench report $(DEMO_OUT)

test: $(STAMP)
	$(PY) -m pytest -q

bench: $(STAMP)
	$(PY) -m benchmarks

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis .ruff_cache build *.egg-info
