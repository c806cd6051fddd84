"""The paper's prescribed performance controller (imports :mod:`sim.model`):
:mod:`sim.control.controller` (the two levels together), :mod:`sim.control.funnel` (gains,
funnels, reference velocity), :mod:`sim.control.input_law` (the input law and the grasp
geometry), :mod:`sim.control.options` (the options that are not in the paper) and
:mod:`sim.control.jacobians` (the law's analytic derivatives for the implicit solver)."""
