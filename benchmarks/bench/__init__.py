"""
The parts of ``make bench`` (``benchmarks/run.py``): timing helpers and one module per section.

* :mod:`.timing` -- interleaved best-of rounds, medians, ratios; a ``run.py --worker``
  subprocess; :mod:`.report` -- the report's lines and targets; :mod:`.models` -- the robots
  and states timed; :mod:`.workers` -- the plain-path and startup subprocess bodies.
* one module per section, each with a ``section_*(rep, ...)`` that adds its lines and target
  rows to the report: :mod:`.machine`, :mod:`.single`, :mod:`.batch`, :mod:`.other_functions`,
  :mod:`.regressor`, :mod:`.identify_workers`, :mod:`.scaling`, :mod:`.node` (node latency and
  measured effort, from ``node_latency.py`` and ``effort.py``), :mod:`.startup`,
  :mod:`.jit_cost`, :mod:`.trees` (kinematic trees against Pinocchio).
"""

from pathlib import Path

#: the ``benchmarks`` folder (``run.py``, ``results.md``)
HERE = Path(__file__).resolve().parents[1]
#: the repository
ROOT = HERE.parent
