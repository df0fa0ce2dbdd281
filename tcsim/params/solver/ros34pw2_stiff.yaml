# solver=ros34pw2_stiff: the ROS34PW2 W-method of tcsim/params/solver/ros34pw2.yaml with half its tolerances (the
# default's / 8), a 6 ms step cap and the stiff DOFs' velocities (wheelset z and roll, track masses: tcsim.state's
# fast_dofs) at a tenth of the weight of the other components in the error norm. For vehicles with a stiff,
# undamped suspension element whose ringing sets the step: the bogie car (vehicle=cooperrider selects it; its
# secondary yaw spring 2.71e6 N/m per side and no yaw damper). There the error estimate of the fast DOFs'
# velocities (wheelset roll and spin, track vertical) rejects most steps and holds ROS2 at solver=tight to 0.4 ms
# on average. Against ROS2 at a 0.5 ms step and tight's tolerances / 100 the bogie car's QF1 and QF1d err by at
# most 0.23 % with this set on routes 1-6 (initial curves, both kink readings) and the kinked parabola of routes 1
# and 3, where ROS2 at tight errs by up to 1.0 % (route 2), in about a fifth of tight's time (docs/vehicles.md,
# Speed). Every other setting as tcsim/params/solver/default.yaml.
defaults:
  - ros34pw2
  - _self_

step: 0.006              # largest step [s] (ros34pw2: 0.012, where the bogie car's QF1 on route 1 errs by 0.53 %
                         # with the fast DOFs excluded)
atol_q: 3.125e-7         # [m, rad] half of ros34pw2's: at its tolerances the two hands of route 1 differ by 0.82 %
atol_u: 3.125e-5         # [m/s, rad/s] of the wheelsets' lateral displacement in the curve (1 % allowed: tests/
rtol: 3.125e-5           # [-] tcsim/test_bogie.py), at these by 0.54 %, for 15 % more time
jac_every: 50         # accepted steps between Jacobians [-]: the default's (ros34pw2's 20 was not measured on this car)
error_fast_weight: 0.1   # [-] weight of the fast DOFs' velocity errors (1, ros34pw2's: QF1 on route 1 0.46 % off at
                         # 0.012 s, 3.1x the two-axle car's time; 0, excluded: the hands differ by 1.3 % at 0.006 s)
