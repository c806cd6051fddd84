"""Pictures of an execution, the top room of ``sim/``: :mod:`sim.figures.plots` (the plots) and
:mod:`sim.figures.render` (the robots' stills and animation)."""
