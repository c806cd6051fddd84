"""Simulation of the paper's cooperative manipulation: N agents rigidly grasping one object.

* :mod:`sim.kinematics`: rigid-grasp kinematics (roll-pitch-yaw poses, ``J_O``, ``J_Oi``, the
  grasp matrix ``G``);
* :mod:`sim.params` and :mod:`sim.plant`: the object and agent parameters and the coupled
  object-agent dynamics, the part hidden from the controller; :mod:`sim.closed_loop` the same
  equations in the fast form the integrator calls;
* :mod:`sim.funnel`, :mod:`sim.controller`, :mod:`sim.trajectory`: the paper's prescribed
  performance controller, its funnels and gains, and the desired trajectories;
* :mod:`sim.execute`: execution of a timed run, one stiff integration per transition;
  :mod:`sim.verify` the verdicts; :mod:`sim.results` the JSON result; :mod:`sim.plots` the plots;
* :mod:`sim.paper`: the paper's example; ``python -m sim`` runs it;
* :mod:`sim.errors`: the errors, rooted at :class:`~sim.errors.SimulationError`.
"""
