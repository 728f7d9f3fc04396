# pdw: `make parts` builds generated/ from bom/; `make test` runs the fast tests, `make test-all` all.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: parts test test-all check report maps stress compare3d bench stale clean-venv viewer

$(STAMP): requirements.txt pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.txt
	$(BIN)/python -m pip install --quiet --no-deps -e .
	touch $(STAMP)

# `make parts`: build the design of bom/, run the gate (`pdw check`) and release the STL,
# params.yaml and massprops.json into generated/ only when it passes (a failing design goes
# to generated/candidate/ and make exits 1 naming the failed criteria); the report is
# written either way, from the same gate result: `pdw parts --report` writes it in the same
# process, from the design and gate result in memory (the bytes `pdw report` writes).
# `make parts CHECK=0` releases without the gate (the report then says the design was not
# checked).
CHECK ?= 1
NO_CHECK := $(if $(filter 0,$(CHECK)),--no-check)

parts: $(STAMP)
	$(BIN)/pdw parts --report $(NO_CHECK)

# The walking-envelope gate (and the stress verdict): exit 1 naming every failed criterion.
check: $(STAMP)
	$(BIN)/pdw check

report: $(STAMP)
	$(BIN)/pdw report

maps: $(STAMP)
	$(BIN)/pdw maps

stress: $(STAMP)
	$(BIN)/pdw stress

# 3D (MuJoCo) walks next to the planar gaits: generated/compare3d.json, .png (about 1.5 min).
compare3d: $(STAMP)
	$(BIN)/pdw compare3d

# `make test`: the fast tier (every test not marked slow), one pytest-xdist worker per core
# (2 min 15 s on 2 idle cores, 3 min 45 s in one process); `make test-all`: every test, in one
# process (CI: the kill, lock and timing-sensitive slow tests run alone). pytest exits 5
# when it collected no test: that is a failure here, not a pass.
PYTEST = rc=0; $(BIN)/python -m pytest -q $(1) $(PYTEST_ARGS) || rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make $@: pytest collected no tests"; exit 1; fi; exit $$rc

test: $(STAMP)
	@$(call PYTEST,-m "not slow" -n auto)

test-all: $(STAMP)
	@$(call PYTEST,)

# Fails when the committed generated/ differs from what bom/ and the code produce.
stale: $(STAMP)
	$(BIN)/pdw parts --check-stale

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_parts.py
	$(BIN)/python benchmarks/bench_kneed.py

# The report's 3D viewer: rebuild pipeline/report/viewer/viewer.bundle.js (three.js with
# GLTFLoader and OrbitControls, minified by esbuild) from the pinned package-lock.json, and
# its manifest.json (sha256). Needs node and npm; the bundle is committed, so `make parts`
# does not. The build is reproducible: the same lock file gives the same bytes.
viewer:
	cd pipeline/report/viewer && npm ci --no-audit --no-fund && npm run build

clean-venv:
	rm -rf $(VENV)
