# quadftc-pyomo: every target creates .venv and installs the package when missing.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
BENCH_STAMP := $(VENV)/.installed-bench
EXTRAS_STAMP := $(VENV)/.installed-extras
PYTEST_ARGS ?=

.PHONY: all venv test test-extras test-all lint reproduce figures claims timings loop-outside diagnose validate docs campaign thrust-dir thrust-dir-robustness clean help

help:
	@echo "make reproduce  - run the paper's scenario and regenerate results/ (figures, claims.md)"
	@echo "make test       - fast test suite (creates .venv and installs the package)"
	@echo "make test-extras - the tests that need do-mpc, dask and rotorpy (installs them; CI runs it)"
	@echo "make test-all   - every test: the slow tier and the extras too"
	@echo "make lint       - ruff"
	@echo "make docs       - regenerate the generated tables of docs/"
	@echo "make timings    - solver-timing benchmark (results/timings.md)"
	@echo "make loop-outside - loop time outside the NMPC per plant step: now vs 3b7d46b and vs QUADFTC_JIT=0 (results/loop_outside.md, ~2 min)"
	@echo "make diagnose   - IDAES structural diagnostics of both NMPC models"
	@echo "make real-motors - rotor-lag study (results/real_motors.md, ~3 min on 2 cores)"
	@echo "make campaign   - fault campaigns stuck_grid, stuck_grid_plants (both plants), drag_sensitivity, and the checks (results/campaigns/)"
	@echo "make thrust-dir - score the thrust-direction FTC: its campaigns (resumed), then results/thrust_dir.{md,png}"
	@echo "make thrust-dir-robustness - real time and robustness of thrust_dir on the issue's 3 flights (docs/thrust_direction.md; ~6 min, 1 core)"
	@echo "make sweeps     - where the claims hold: family and open choices, FDI ROC (results/sweeps/, results/fdi_roc.*; ~20 min)"
	@echo "make mutants    - mutation testing, writes results/mutation.md (84 min from scratch; not for CI)"

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

# the fast tier: about 2 minutes on 2 cores (docs/testing.md, "Time budget")
test: $(STAMP)
	$(PY) -m pytest -q -m "not slow and not extras" --durations=15 $(PYTEST_ARGS)

# the tests that need the optional extras (do-mpc, dask, rotorpy); CI runs it after `make test`
test-extras: $(EXTRAS_STAMP)
	$(PY) -m pytest -q -m "extras and not slow" --durations=15 $(PYTEST_ARGS)

test-all: $(EXTRAS_STAMP)
	$(PY) -m pytest -q --durations=15 $(PYTEST_ARGS)

lint: $(STAMP)
	$(PY) -m ruff check quadftc_pyomo tests

validate: $(STAMP)
	$(PY) -m quadftc_pyomo validate scenarios/*.yaml scenarios/extensions/*.yaml

docs: $(STAMP)
	$(PY) -m quadftc_pyomo.docgen.scenario_doc
	$(PY) -m quadftc_pyomo.docgen.blocks
	$(PY) -m quadftc_pyomo.docgen.equations
	$(PY) -m quadftc_pyomo.docgen.architecture
	$(PY) -m quadftc_pyomo.docgen.physics_table

# the plant and FDI in their Python source (QUADFTC_JIT=0) against the fast path, back to back
loop-outside: $(STAMP)
	$(PY) -m quadftc_pyomo.studies.bench.outside --out results/loop_outside.md

diagnose: $(STAMP)
	$(PY) -m quadftc_pyomo diagnose

reproduce: $(STAMP)
	$(PY) -m quadftc_pyomo.reproduce --out results

$(BENCH_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[test,bench]'
	touch $(BENCH_STAMP)

$(EXTRAS_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[test,bench,dask,rotorpy]'
	touch $(EXTRAS_STAMP) $(BENCH_STAMP)

timings: $(BENCH_STAMP)
	$(PY) -m quadftc_pyomo bench --scenario scenarios/alpha_change.yaml --out results

# re-running resumes: finished cases are kept (docs/campaign.md)
campaign: $(STAMP)
	$(PY) -m quadftc_pyomo campaign campaigns/stuck_grid.yaml --out results/campaigns/stuck_grid \
		--compare-workers 40
	$(PY) -m quadftc_pyomo campaign campaigns/stuck_grid_plants.yaml \
		--out results/campaigns/stuck_grid_plants
	$(PY) -m quadftc_pyomo campaign campaigns/drag_sensitivity.yaml \
		--out results/campaigns/drag_sensitivity
	$(PY) -m quadftc_pyomo.studies.campaign.checks campaigns/stuck_grid_plants.yaml \
		--out results/campaigns/stuck_grid_plants > results/campaigns/stuck_grid_plants/checks.txt; \
		s=$$?; cat results/campaigns/stuck_grid_plants/checks.txt; exit $$s

# docs/thrust_direction_eval.md: the new controller's cases (resumed; exit 5, some case crashed,
# still scores: a crash is a row without a verdict), then the page from the stores. The held-out
# files are meant to run only once the controller's parameters are frozen.
THRUST_DIR_CAMPAIGNS := thrust_dir_grid thrust_dir_heldout thrust_dir_heldout_family
thrust-dir: $(STAMP)
	@for c in $(THRUST_DIR_CAMPAIGNS); do \
		$(PY) -m quadftc_pyomo campaign campaigns/$$c.yaml --out results/campaigns/$$c; \
		s=$$?; [ $$s -eq 0 ] || [ $$s -eq 5 ] || exit $$s; \
	done
	$(PY) -m quadftc_pyomo.studies.thrust_dir

# real time and robustness of thrust_dir on its three flights: writes two sections of docs/thrust_direction.md
thrust-dir-robustness: $(STAMP)
	$(PY) -m quadftc_pyomo.studies.thrust_dir_robustness

# docs/claims.md: campaigns resume; make reproduce reads results/sweeps/holds.json
.PHONY: sweeps
sweeps: $(STAMP)
	$(PY) -m quadftc_pyomo.studies.sweeps --out results --workers 2

real-motors: $(STAMP)
	$(PY) -m quadftc_pyomo.studies.real_motors --out results

clean:
	rm -rf $(VENV) .pytest_cache build *.egg-info

# ---- mutation testing (docs/testing.md): not for CI; 84 min from scratch, less when build/mutation is kept (incremental); writes results/mutation.md
MUT_STAMP := $(VENV)/.installed-mutation
MUT_DIR   := build/mutation
MUT_TREE  := quadftc_pyomo tests scenarios campaigns examples docs results README.md Makefile pyproject.toml

$(MUT_STAMP): $(STAMP)
	$(PY) -m pip install --quiet -e '.[test,mutation]'
	touch $(MUT_STAMP)

.PHONY: mutants
mutants: $(MUT_STAMP)
	mkdir -p $(MUT_DIR)
	tar --exclude=__pycache__ -cf - $(MUT_TREE) | tar -xf - -C $(MUT_DIR)
	cd $(MUT_DIR) && QUADFTC_JIT=0 $(CURDIR)/$(VENV)/bin/mutmut run --max-children 2
	$(PY) -m tests.support.mutation_report $(MUT_DIR) results/mutation.md
