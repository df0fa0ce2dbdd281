# solver=ros34pw2_stiff: the ROS34PW2 W-method of tcsim/params/solver/ros34pw2.yaml (its tolerances, the default's
# / 4) with a 6 ms step cap and the stiff DOFs' velocities (wheelset z and roll, track masses: tcsim.state's
# fast_dofs) at a tenth of the weight of the other components in the error norm. For vehicles with a stiff,
# undamped suspension element whose ringing sets the step: the bogie car (vehicle=cooperrider selects it; its
# secondary yaw spring 2.71e6 N/m per side and no yaw damper). There the error estimate of the fast DOFs'
# velocities (wheelset roll, spin, track vertical) rejects most steps and holds ROS2 at tight tolerances to
# 0.4 ms on average; with this set QF1 of the bogie car errs by at most 0.23 % on routes 1-6 (initial curves,
# both kink readings) and the kinked parabola of routes 1 and 3, against ROS2 at a 0.5 ms step and tight's
# tolerances / 100, where ROS2 at tight errs by up to 1.0 % (route 2), in about a fifth of tight's time
# (docs/vehicles.md, Speed). Every other setting as tcsim/params/solver/default.yaml.
defaults:
  - ros34pw2
  - _self_

step: 0.006              # largest step [s] (ros34pw2: 0.012, where the bogie car's QF1 on route 1 errs by 0.53 %;
                         # 0.008: 0.41 %, route 2 0.37 %)
error_fast_weight: 0.1   # [-] weight of the fast DOFs' velocity errors (1: 0.46 % on route 1 at 0.012 s, 3.1x
                         # the two-axle car's time; 0: excluded, 0.14 % on route 1 at 0.006 s)
