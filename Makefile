# The two commands a fresh machine needs: `make demo` and `make test`.
.PHONY: setup demo test test-core check lint bench

SOURCES = recipes blender_bridge server tests benchmarks scripts

setup:
	@bash scripts/setup.sh

demo: setup
	.venv/bin/blender-procedural demo --out-dir out

# Static checks, then every test (the Blender ones against a real headless Blender).
test: setup check
	.venv/bin/python -m pytest -q -ra

# The pure core alone: no Blender, a few seconds.
test-core: setup
	.venv/bin/python -m pytest -q tests/core

# Lint, format and the type checker (mypy; its settings are in pyproject.toml).
check: setup
	.venv/bin/python -m ruff check $(SOURCES)
	.venv/bin/python -m ruff format --check $(SOURCES)
	.venv/bin/python -m mypy

lint: check

bench: setup
	.venv/bin/python benchmarks/bench_tube.py
