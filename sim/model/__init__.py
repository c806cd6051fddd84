"""The model of the coupled system, the bottom room of ``sim/`` (above :mod:`sim.errors` only):
:mod:`sim.model.kinematics` (rigid-grasp kinematics), :mod:`sim.model.params` (the object and
agent parameters), :mod:`sim.model.trajectory` (the desired trajectories),
:mod:`sim.model.robots` (the robot models and the MuJoCo scene) and :mod:`sim.model.paper`
(the paper's example: workspace, runs, initial state)."""
