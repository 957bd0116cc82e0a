# The two commands a fresh machine needs: `make demo` and `make test`.
.PHONY: setup demo test lint bench

setup:
	@bash scripts/setup.sh

demo: setup
	.venv/bin/blender-procedural demo --out-dir out

test: setup
	.venv/bin/python -m ruff check recipes blender_bridge server tests benchmarks
	.venv/bin/python -m pytest -q -ra

lint: setup
	.venv/bin/python -m ruff check recipes blender_bridge server tests benchmarks
	.venv/bin/python -m ruff format --check recipes blender_bridge server tests benchmarks

bench: setup
	.venv/bin/python benchmarks/bench_tube.py
