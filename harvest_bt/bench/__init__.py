"""Benchmarks: ``harvest-bt bench NAME [--json]``. Speed is measured here, never in timed tests.

Each benchmark is a module with ``run(quick: bool) -> dict`` (the JSON it prints) and a one-line
docstring; ``quick`` runs a smaller version (used by the test suite to check the benchmark works,
never to assert a speed).
"""

BENCHMARKS = {
    "ticks": "harvest_bt.bench.ticks",
    "detect": "harvest_bt.bench.detect",
    "plan": "harvest_bt.bench.plan",
    "sim": "harvest_bt.bench.sim",
    "fuzzy": "harvest_bt.bench.fuzzy",
    "criteria": "harvest_bt.bench.criteria",
}
