"""Verdicts on an execution (imports :mod:`sim.model`, :mod:`sim.control` and
:mod:`sim.integrator`): :mod:`sim.verdicts.results` (the records and the JSON result),
:mod:`sim.verdicts.peaks`, :mod:`sim.verdicts.mitl_verdict`, :mod:`sim.verdicts.verify` (the
task-space verdicts and :class:`~sim.verdicts.verify.ExecutionResult`),
:mod:`sim.verdicts.outcome` (the outcome and warnings) and :mod:`sim.verdicts.joint_space`
(joint limits, manipulability and body collisions)."""
