"""Benchmarks of fluidplan against its peers, measured side by side in one run.

``table1``   the seed's Table I (GSO vs MAM) beside the paper's numbers
``scale``    solve time / iterations / residual / memory from 256² to 4096², against
             pyamg, scipy's direct solver and scipy's Dijkstra
``quality``  MovingAI problems: success, length / optimum, clearance, turning, time,
             against an octile Dijkstra and scikit-fmm
``reuse``    one solve + K traces against K A* queries and one Dijkstra + K paths

Each ``run(...)`` returns a :class:`~fluidplan.bench.report.Section`; the CLI
(``fluidplan bench``) renders it as text, Markdown or JSON.  Optional peers
(pyamg, scikit-fmm) that are not installed are reported as skipped.
"""

__all__ = ["BENCHES"]

BENCHES = ("table1", "scale", "quality", "reuse")
