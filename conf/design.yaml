# A designer's run (python -m pipeline.design R=900 H=0.12 v=30; docs/design.md): the transition of one
# curve sized by the rules below, every candidate shape simulated with the vehicle at that length, ranked by
# model.qf and checked against the limits below. Fields: pipeline.design.DesignCfg. Every key is overridable,
# e.g. hand=left degrees=[8] shapes=[cosine,idz2] optimiser=exact budget=80 limits.yq=0.9 l0=150 strict=true.
defaults:
  - solver: default         # before vehicle: a vehicle set may name its own solver set (tcsim/params/vehicle/
                            # cooperrider.yaml), and Hydra applies such an override only to a group above it
  - vehicle: hsfv1          # the project's freight car (tcsim/params/vehicle/hsfv1.yaml; ASSUMED values)
  - track: flexible
  - contact: s1002_uic60
  - optimiser: cobyqa       # takes the monotone constraints natively (docs/optimise.md, "Monotone shapes")
  - model: simulation       # simulation | surrogate (fast stand-in: no wheel forces, their checks read n/a)
  - limits: en13803         # limit profile with tiers (conf/limits/: en13803 | tsi_inf | plk; pipeline/limits.py)
  - comfort: en12299        # EN 12299's P_CT and QF2 per candidate (conf/comfort/en12299.yaml)
  - _self_

# ----------------------------------------------------------------- the curve
R: ???                      # circular-curve radius [m] (required)
H: ???                      # cant (outer-rail rise) in the circular curve [m] (required)
v: ???                      # line speed [m/s] (required)
v_min: 22.22                # slowest train [m/s] for the cant excess E = H - s v_min^2/(g R): 80 km/h (ASSUMPTION:
                            # a mixed-traffic freight train speed; give the line's own slowest regular train), 0 <= v_min <= v
hand: right                 # curve direction: left | right
l0: auto                    # transition length [m]: auto (the largest rule minimum, see sizing) or a number
sizing: all                 # whose rule minima size l0=auto: all (every fixed candidate shape, so each meets every
                            # rule) or one candidate name (e.g. cosine, y1_n8)
l_st: 50.0                  # straight before the transition [m] (the paper's 50 m)
l_cc: 100.0                 # circular curve simulated after it [m] (QF window: transition + 100 m)
s_rail: 1.5                 # rail-centre spacing [m] (PAPER-NOTES §4; 1500 mm, the cant reference of EN 13803)

# ------------------------------------------------------------ the whole curve
layout: entry               # entry: straight l_st, transition, l_cc of arc (the paper's route) | whole: the whole
                            # curve, straight l_st -> entry -> arc of l_arc -> exit -> straight l_end, run by the
                            # vehicle in one simulation, every check, QF and P_CT per transition (tcsim.wholecurve)
l_arc: 200.0                # circular arc between the transitions [m] (layout: whole). ASSUMPTION: 200 m keeps
                            # each transition's QF window (its end + 100 m) off the other transition and gives the
                            # body 4.5 s of steady curving at 160 km/h; the limit profile checks arc_time = l_arc / v
l_end: 100.0                # straight after the exit [m] (layout: whole; straight_time = l_end / v is checked;
                            # the QF windows' tail is min(100 m, l_arc, l_end))
exit_shape: mirror          # the exit's shape: mirror (the entry's shape, mirrored about the middle of the arc) or
                            # its own fixed shape (parabola3 bloss cosine sine helmert viennese, y1_n<n>, y2_n<n>, y_n<n>)
l_exit: auto                # exit length [m]: auto (= l0) or a number

# ------------------------------------------------------------ the candidates
# classic: parabola3 bloss cosine sine helmert viennese; standard polynomials y1, y2 of every degree in
# `degrees`; optimised polynomials idz1, idz2, idz3 of every degree (tcsim.optimise, from `start`;
# pairs without a feasible polynomial, e.g. degree 6 with IDZ 3, are skipped and listed).
shapes: [parabola3, bloss, cosine, sine, helmert, viennese, y1, y2, idz1, idz2, idz3]
degrees: [6, 8, 10]
start: y1                   # start of the optimised polynomials: the standard curve y1 | y2 of their degree
budget: 40                  # simulations per optimised polynomial (optimiser.i_lim) [-] (ASSUMPTION: a few minutes
                            # for the whole run on 2 cores; COBYQA converges in 20-40 on the closed-form tests)
strict: false               # a given l0 below a rule minimum: warning (false) or error (true)
top: 4                      # candidates drawn in the figures [-]

optimiser:
  i_lim: ${budget}
  max_restarts: 0
  restart_check: false
  monotone: true            # curvature and cant rise monotonically from 0 to 1/R and H (docs/optimise.md)

# ------------------------------------------- length rules (minimum lengths)
# l_rule = v * X * max g' / limit, X the quantity's change over the transition (docs/design.md)
rules:
  f: 0.056                  # wheel rise speed on the ramp [m/s]: Table 3 of the paper (Koc & Radomski), l_f
  psi: 1.0                  # rate of change of unbalanced acceleration [m/s^3]: Table 3 of the paper, l_psi
  dDdt: 0.050               # rate of change of cant dD/dt [m/s]: EN 13803:2017 recommended limit (ASSUMPTION: the
                            # value as we read the standard, 50 mm/s; its maximum limit is higher)
  dIdt: 0.055               # rate of change of cant deficiency dI/dt [m/s]: EN 13803:2017 recommended limit
                            # (ASSUMPTION: as read, 55 mm/s)
  dDds: 0.00225             # cant gradient dD/ds [-] (m/m): EN 13803:2017 limit for ballasted track (ASSUMPTION: as
                            # read, 2.25 mm/m)

# ---------------------------------------------------------------- limits
limits:
  cant: 0.160               # cant D [m]: EN 13803:2017 recommended limit, ballasted track (ASSUMPTION: as read)
  cant_deficiency: 0.130    # cant deficiency I [m]: EN 13803:2017 recommended limit (ASSUMPTION: as read)
  a_felt: 1.0               # felt lateral acceleration of the body, track plane, 1 s mean [m/s^2] (ASSUMPTION:
                            # a common comfort limit of the quasi-static lateral acceleration)
  jerk: 1.0                 # its rate of change over 1 s [m/s^3]: psi of Table 3 applied to the body (ASSUMPTION)
  yq: 0.8                   # |Y/Q| of any wheel, 2 m sliding mean [-]: EN 14363 flange-climbing limit for R >= 250 m
  sum_y_alpha: 1.0          # Prud'homme: sum Y per axle (2 m sliding mean) <= alpha (10 + P/3) kN, P the static axle
                            # load [kN] (Prud'homme 1967; EN 14363 applies it with alpha per vehicle class)
  dqq: 0.6                  # wheel unloading (Q0 - Q)/Q0, Q0 the static wheel load [-]: EN 14363's limit (there on
                            # twisted track; ASSUMPTION: applied to the run)
  roll: 1.0                 # body roll relative to the track plane [deg] (ASSUMPTION: no standard limit; for
                            # comparing candidates)
  window_m: 2.0             # sliding mean of Y/Q and sum Y [m] (EN 14363); 0 = the raw signal
  comfort_window_s: 1.0     # moving mean of the felt acceleration and the step of its jerk [s] (ASSUMPTION: the 1 s
                            # mean of EN 12299's quasi-static lateral acceleration)

# ------------------------------------------------------------------ export
landxml_step: 1.0           # largest clothoid piece [m] of a transition LandXML has no spiral type for (the paper's
                            # polynomials, the optima; docs/export.md): inside a 1 m piece the cant deviates from
                            # tcsim's by <= 7.4 um, the plan by < 0.02 um (tests/pipeline/design/test_landxml.py)

# where the files go: auto = results/design/R<R>_H<H>_v<v>-<hash of this config> (from the content, never
# from Hydra's run folder), or a folder
out: auto
runtime:
  results_dir: results
  progress: true            # tqdm bar

hydra:
  searchpath:               # the groups vehicle, track, contact and solver: the parameter sets shipped with tcsim
    - pkg://tcsim.params    # (tcsim/params/<group>/<name>.yaml, as conf/config.yaml)
  run:
    dir: ${runtime.results_dir}/.hydra/design/${now:%Y-%m-%d_%H-%M-%S}
  job:
    chdir: false
