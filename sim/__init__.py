"""Simulation of the paper's cooperative manipulation: N agents rigidly grasping one object.

One room per concept, imported one way (``docs/architecture.md``, checked by
``tests/test_architecture.py``): :mod:`sim.errors` <- :mod:`sim.model` <- (:mod:`sim.control`,
:mod:`sim.integrator`) <- (:mod:`sim.plants`, :mod:`sim.verdicts`) <- :mod:`sim.run` <-
:mod:`sim.figures`. Modules import each other by full module path; this ``__init__`` exports
nothing.

* :mod:`sim.model`: rigid-grasp kinematics (:mod:`sim.model.kinematics`: roll-pitch-yaw poses,
  ``J_O``, ``J_Oi``, the grasp matrix ``G``), the object and agent parameters
  (:mod:`sim.model.params`), the desired trajectories (:mod:`sim.model.trajectory`), the robot
  models and the MuJoCo scene (:mod:`sim.model.robots`) and the paper's example
  (:mod:`sim.model.paper`; ``python -m sim`` runs it);
* :mod:`sim.control`: the paper's prescribed performance controller
  (:mod:`sim.control.controller`), made of its two levels: :mod:`sim.control.funnel` (the gains,
  the position and velocity funnels, the reference velocity) and :mod:`sim.control.input_law`
  (``u_i = -c_i g_v J_Oi^{-T} P_v^{-1} R_v eps_v`` and the grasp geometry);
  :mod:`sim.control.options` the options that are not in the paper; :mod:`sim.control.jacobians`
  the law's analytic derivatives for the implicit solver;
* :mod:`sim.integrator`: the integrator and its settings (:mod:`sim.integrator.solver`,
  :mod:`sim.integrator.radau`);
* :mod:`sim.plants`: the coupled object-agent dynamics, the part hidden from the controller
  (:mod:`sim.plants.plant`), the same equations in the fast form the integrator calls
  (:mod:`sim.plants.closed_loop`) and compiled (:mod:`sim.plants.core_model`), and the robots in
  a physics engine (``settings.plant = "mujoco"``, docs/robots.md: :mod:`sim.plants.mujoco_plant`);
* :mod:`sim.verdicts`: the records and the JSON result (:mod:`sim.verdicts.results`), the
  verdicts (:mod:`sim.verdicts.verify`, :mod:`sim.verdicts.peaks`,
  :mod:`sim.verdicts.mitl_verdict`, :mod:`sim.verdicts.joint_space`) and the outcome
  (:mod:`sim.verdicts.outcome`);
* :mod:`sim.run`: execution of a timed run, one stiff integration per transition
  (:mod:`sim.run.execute`), through the compiled core (:mod:`sim.run.core`,
  :mod:`sim.run.core_radau`, docs/sim-core.md), or by the robots in MuJoCo
  (:mod:`sim.run.robots`);
* :mod:`sim.figures`: the plots (:mod:`sim.figures.plots`) and the robots' stills and animation
  (:mod:`sim.figures.render`);
* :mod:`sim.errors`: the errors, rooted at :class:`~sim.errors.SimulationError`.
"""
