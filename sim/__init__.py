"""Simulation of the paper's cooperative manipulation: N agents rigidly grasping one object.

:mod:`sim.kinematics` holds the rigid-grasp kinematics (roll-pitch-yaw poses, ``J_O``,
``J_Oi``, the grasp matrix ``G``); :mod:`sim.plant` the coupled object-agent dynamics, the
part hidden from the controller; :mod:`sim.errors` the errors, rooted at
:class:`~sim.errors.SimulationError`.
"""
