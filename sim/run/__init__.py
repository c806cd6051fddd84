"""Execution of a timed run (this room will also hold execute, the solver and Radau when
``sim/`` is reorganised): :mod:`sim.run.robots`, the run executed by robots in MuJoCo."""
