"""Speed benchmarks: one module per layer, each with ``main(argv) -> int`` printing its table.

Run them with ``python -m benchmarks [NAME ...] [OPTIONS]`` (``make bench`` runs all); the
targets live here, not in timed tests. Figures and the machine they came from: docs/benchmarks.md.
"""
