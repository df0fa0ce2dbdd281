# solver=tight: ROS2 as tcsim/params/solver/default.yaml with every tolerance a tenth of the default's. For
# vehicles whose stiff suspension makes the default tolerances, not the step, the integration error: the bogie
# car (vehicle=cooperrider, its secondary yaw spring 2.71e6 N/m per side) errs in QF1 on route 1 by 0.89 % at the
# default tolerances and by 0.39 % at these, against the 4x finer / 100x tighter reference (docs/vehicles.md,
# Checks). The bogie car runs at its own set (ros34pw2_stiff.yaml, which vehicle=cooperrider selects);
# its bench's reference is ROS2 at this set's tolerances / 100 and a quarter of the step.
defaults:
  - default
  - _self_

atol_q: 2.5e-7       # absolute tolerance on positions [m, rad] (the default's / 10)
atol_u: 2.5e-5       # absolute tolerance on velocities [m/s, rad/s] (the default's / 10)
rtol: 2.5e-5         # relative tolerance [-] (the default's / 10)
