"""The plants the controller drives: :mod:`sim.plants.mujoco_plant`, the robots and the object
in MuJoCo (the lumped plant joins this room when ``sim/`` is reorganised)."""
