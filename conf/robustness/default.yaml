# Model variants of `tcsim robustness results/<experiment>` (docs/robustness.md).
# Not a Hydra group of the defaults list: read by pipeline.studies.robustness.load_variants.
# Each variant is a list of Hydra overrides of the conf tree, applied on top of every route's stored job
# config (a key=value sets that key; a group=option, e.g. vehicle=hsfv1_literal, replaces the whole group,
# and where that option selects another group's set, e.g. vehicle=cooperrider its solver set, the leaves
# that set changes, unless the job set them itself: pipeline.studies.robustness.apply_overrides).
# The ranking is always by the experiment's own QF reading (model.qf), under the variant's solver.kinks.
# Refused keys (they define the batch's curves or its reading): route, demand, initial, job, experiment,
# runtime, quick, model.kind, model.qf.
# Variants whose resulting config equals another's on a route are simulated once and reported under
# both names (e.g. spin_dof, tread_multi and kinks_pointwise equal the baseline of the default model).
variants:
  baseline: []                                # the experiment's own model
  c_y_30: [vehicle.suspension.c_y=3.0e4]      # [N s/m] per corner: low end of the plausible range
                                              # (conf/plausible/hsfv1.yaml; below ~30 kN s/m the car hunts)
  c_y_60: [vehicle.suspension.c_y=6.0e4]      # [N s/m] per corner: high end of the plausible range
  spin_nominal: [vehicle.wheelset.spin=nominal]            # spin = v / r0 (MODEL.md §1)
  spin_free_rolling: [vehicle.wheelset.spin=free_rolling]  # quasi-static spin, Kalker's linear weights
  spin_dof: [vehicle.wheelset.spin=dof]                    # spin rate a DOF of each wheelset
  tread_single: [solver.tread_contact=single, solver.contact_smoothing=1.0e-4]  # one tread candidate per
                                              # wheel, with the 1e-4 m contact smoothing it needs
                                              # (tcsim/params/solver/default.yaml)
  tread_multi: [solver.tread_contact=multi, solver.contact_smoothing=0.0]       # three tread candidates
  kinks_pointwise: [solver.kinks=pointwise]   # the paper's Eqs. 14-15 at the ramp kinks
  kinks_impulse: [solver.kinks=impulse]       # the frame's angular-velocity jumps applied (MODEL.md §2)
  calibrated: [vehicle=hsfv1_calibrated]      # the vehicle calibrated to the paper's Table 4 optima
                                              # (tcsim calibrate; tcsim/params/vehicle/hsfv1_calibrated.yaml)
  bogie_car: [vehicle=cooperrider]            # a second vehicle: the four-axle car on Cooperrider's bogies
                                              # (tcsim/params/vehicle/cooperrider.yaml, docs/vehicles.md), at the
                                              # settings of the solver set it selects (tcsim/params/solver/
                                              # ros34pw2_stiff.yaml), the run's solver.kinks kept
