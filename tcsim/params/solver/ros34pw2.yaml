# solver=ros34pw2: the third-order ROS34PW2 W-method (Rang & Angermann 2005; tcsim.integrator) with its own step
# and tolerances; every other setting as tcsim/params/solver/default.yaml. Measured against the reference of `make bench`
# (ROS2 at 0.5 ms, tolerances / 100) on the five bench cases under both kink readings: docs/performance.md.
defaults:
  - default
  - _self_

method: ros34pw2
step: 0.016          # largest step [s]: the error estimate, not this cap, sets most steps (about 6-7 ms on the
                     # bench cases)
jac_every: 20        # accepted steps between Jacobians [-]: with a stale Jacobian the W-method leaves small parasitic
                     # oscillations of the stiff DOFs that QF1 rectifies into a bias (docs/performance.md); 20 instead
                     # of the default's 50 keeps it down at the longer steps. 12 ms / 50: 8 % more evaluations and
                     # QF errors up to 0.36 / 0.43 / 0.36 % (bench cases / 24 other curves / 36 optimiser trial curves);
                     # 16 ms / 20: 0.31 / 0.42 / 0.46 %
atol_q: 6.25e-7      # [m, rad] a quarter of the default's: at the default's tolerances the adaptive steps grow to
atol_u: 6.25e-5      # [m/s, rad/s] 8-10 ms and QF1 errs by up to 0.8 % (the kinked parabola, pointwise)
rtol: 6.25e-5        # [-]
