"""The model of the coupled system (this room will also hold kinematics, params and the
desired trajectories when ``sim/`` is reorganised): :mod:`sim.model.robots`, the robot models
and the MuJoCo scene."""
