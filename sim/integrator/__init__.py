"""The numerical integrator, not a step of the paper (imports :mod:`sim.model`):
:mod:`sim.integrator.radau` (the in-project Radau IIA) and :mod:`sim.integrator.solver` (the
solver classes and :class:`~sim.integrator.solver.SolverSettings`, which the verdicts record)."""
