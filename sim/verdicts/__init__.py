"""Verdicts on an execution: :mod:`sim.verdicts.joint_space`, joint limits, manipulability and
body collisions (today's task-space verdicts join this room when ``sim/`` is reorganised)."""
