"""Execution of a timed run (imports every room but :mod:`sim.figures`):
:mod:`sim.run.execute` (one integration per transition of the lumped plant),
:mod:`sim.run.core` and :mod:`sim.run.core_radau` (the compiled core), :mod:`sim.run.robots`
(the run executed by robots in MuJoCo) and :mod:`sim.run.caches` (every compiled cache built,
numba's compilations counted)."""
