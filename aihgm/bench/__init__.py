"""Benchmarks, run as ``aihgm bench NAME [--json]``.

Each module ``aihgm.bench.NAME`` defines ``run(quick: bool = False) -> dict``; speeds are reported next to a
baseline measured in the same run, as ratios.
"""
