"""Simulation of the paper's cooperative manipulation: N agents rigidly grasping one object.

* :mod:`sim.kinematics`: rigid-grasp kinematics (roll-pitch-yaw poses, ``J_O``, ``J_Oi``, the
  grasp matrix ``G``);
* :mod:`sim.params` and :mod:`sim.plant`: the object and agent parameters and the coupled
  object-agent dynamics, the part hidden from the controller; :mod:`sim.closed_loop` the same
  equations in the fast form the integrator calls;
* :mod:`sim.controller`: the paper's prescribed performance controller, made of its two
  levels: :mod:`sim.funnel` (the gains, the position and velocity funnels, the reference
  velocity) and :mod:`sim.input_law` (``u_i = -c_i g_v J_Oi^{-T} P_v^{-1} R_v eps_v`` and the
  grasp geometry); :mod:`sim.options` the options that are not in the paper;
  :mod:`sim.jacobians` the law's analytic derivatives for the implicit solver;
  :mod:`sim.trajectory` the desired trajectories;
* :mod:`sim.execute`: execution of a timed run, one stiff integration per transition, with the
  integrator of :mod:`sim.solver` (:mod:`sim.radau`); :mod:`sim.verify` the verdicts;
  :mod:`sim.results` the records and the JSON result; :mod:`sim.plots` the plots;
* the robots in a physics engine (``settings.plant = "mujoco"``, docs/robots.md):
  :mod:`sim.model.robots` (the robot models and the MuJoCo scene),
  :mod:`sim.plants.mujoco_plant` (the stepping loop), :mod:`sim.run.robots` (the run and
  its result),
  :mod:`sim.verdicts.joint_space` (joint limits, manipulability, collisions) and
  :mod:`sim.render` (stills and the animation);
* :mod:`sim.paper`: the paper's example; ``python -m sim`` runs it;
* :mod:`sim.errors`: the errors, rooted at :class:`~sim.errors.SimulationError`.
"""
