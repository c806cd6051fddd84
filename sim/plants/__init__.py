"""The plants the controller drives (imports :mod:`sim.model` and :mod:`sim.control`):
:mod:`sim.plants.plant` (the lumped coupled object-agent dynamics), :mod:`sim.plants.closed_loop`
(the same equations in the fast form the integrator calls), :mod:`sim.plants.core_model` (the
closed loop on flat arrays, compiled by numba) and :mod:`sim.plants.mujoco_plant` (the robots and
the object in MuJoCo)."""
