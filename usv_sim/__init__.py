"""CyberShip II simulator core (no ROS): dynamics, drive energy, guidance, traffic, scoring.

Modules: :mod:`~usv_interfaces_py.vessel` (vessel parameters), :mod:`~usv_sim.cybership2` (3-DOF
model), :mod:`~usv_sim.motor` (DC drive, eq. 4-9), :mod:`~usv_sim.energy` (the planner's
speed-mode energy), :mod:`~usv_sim.guidance`, :mod:`~usv_sim.traffic`,
:mod:`~usv_sim.encounter`, :mod:`~usv_sim.simulation`.
"""
