# Four-axle bogie car: a car body on two bogies of Cooperrider's design, each bogie frame on two wheelsets
# (topology "bogie", tcsim.bogie; docs/vehicles.md).
# Sources:
#   [C72]  N.K. Cooperrider, "The hunting behavior of conventional railway trucks", ASME J. Eng. Industry 94
#          (1972) 752-762: the bogie (truck) - wheelset and frame masses and yaw inertias, the primary
#          lateral and longitudinal and the secondary lateral stiffness and damping, the geometry.
#   [TJ94] H. True, J.C. Jensen, "Parameter study of hunting and chaos in railway vehicle dynamics", Proc. 13th
#          IAVSD Symposium (1994), Veh. Syst. Dyn. 23 (suppl.) 508-521, Table 1: the same parameter values of
#          [C72] as used in the bifurcation studies of the Cooperrider bogie (True & Kaas-Petersen 1983,
#          Kaas-Petersen 1986, Isaksen & True 1997).
#   [ZD06] K. Zboinski, M. Dusza, "Development of the method and analysis for non-linear lateral stability of
#          railway vehicles in a curved track", Veh. Syst. Dyn. 44 (suppl.) (2006) 147-157: the full 4-axle car
#          on two such bogies (its car body data are not given there in full).
#   [KP86] Ch. Kaas-Petersen, "Chaos in a railway bogie", Acta Mechanica 61 (1986) 89-107: Cooperrider's bogie
#          alone (7 DOFs, body fixed, rigid track, conical wheels, flange as a dead-band spring); its contact
#          ellipse a_e = 6.578 mm, b_e = 3.934 mm and G pi a_e b_e = 6.563e6 N, as quoted (with the misprint of
#          its G = 8.08e8 Pa, 100x too small) by B. Hassard, Maple worksheet "Differential equations for a
#          railway wheelset (bogie)", Univ. Ulm 1999 (bifurcation.de/brian/whset1.html).
#   [IW98] S. Iwnicki, "The Manchester benchmarks for rail vehicle simulation", Veh. Syst. Dyn. 30 (1998)
#          295-313: the benchmark coach, whose body mass, pitch inertia, bogie spacing, primary vertical
#          stiffness and secondary vertical damping the ASSUMPTION values below equal (as tabulated from [IW98]
#          in the TTB-2D train-track-bridge model's vehicle file; its other values were not retrievable).
# The values marked [C72/TJ94] are those tabulated in [TJ94] after [C72], as carried over into this project
# from the literature; they could not be re-read from the original papers in this project's environment.
# Every primary spring is per axle box (one each side of each wheelset) and every secondary spring and damper
# per side (one each side of each bogie), as in the published model of the bogie (the lateral and yaw motions
# of its wheelsets and frame; its forces "2 k" on the frame): with these values and that model's contact, an
# independent linearisation gives the published linear critical speed of the bogie alone on the cone 0.05,
# 68.66 m/s (bifurcation.de exd10, after [KP86]), to 0.01 %, and no other reading of the factor 2 does
# (read per bogie and without k6 it gives 53.5 m/s; docs/vehicles.md, "Against the published critical
# speed"). That reproduction, not a re-reading of [C72], is the evidence for the per-side reading of the
# secondary values and for k6 below.
# Cooperrider's model is lateral only (no vertical, roll or pitch data): every vertical, roll and pitch value,
# the car body and the bogie spacing are ASSUMPTION (passenger-coach values; plausible ranges in
# conf/plausible/cooperrider.yaml).
# The solver set this car's simulations need (tcsim/params/solver/ros34pw2_stiff.yaml: ROS34PW2, a 6 ms step cap,
# the stiff DOFs' velocities at a tenth of the weight in the error norm): its undamped secondary yaw spring rings
# and, at the default solver's tolerances, leaves QF1 on route 1 0.89 % off the 4x finer / 100x tighter reference;
# with this set QF1 errs by at most 0.23 % on routes 1-6, both kink readings (docs/vehicles.md, Checks, Speed).
# Selecting this vehicle selects that solver set, in the Hydra tree (vehicle=cooperrider) and in
# tcsim.load_system("cooperrider"); a solver named explicitly (solver=tight, load_system(..., solver="default"))
# and any solver.<key>=... override still win.
defaults:
  - override /solver@_global_.solver: ros34pw2_stiff
  - _self_

name: cooperrider
body:
  mass: 32000.0       # car body mass [kg] (ASSUMPTION: [ZD06] gives no full data; the [IW98] coach body's)
  I_roll: 5.6e4       # roll inertia about the CoM [kg m^2] (ASSUMPTION)
  I_pitch: 1.97e6     # pitch inertia [kg m^2] (ASSUMPTION: the [IW98] coach body's)
  I_yaw: 1.97e6       # yaw inertia [kg m^2] (ASSUMPTION)
  h_cg: 1.6           # CoM height above rail top [m] (ASSUMPTION)
wheelset:
  mass: 1022.0        # wheelset mass [kg] [C72/TJ94]
  I_roll: 678.0       # roll = yaw inertia [kg m^2]: the yaw inertia of [C72/TJ94] (roll taken equal, as hsfv1)
  I_spin: 100.0       # spin inertia about the axle [kg m^2] (ASSUMPTION)
  spin: dof           # as tcsim/params/vehicle/hsfv1.yaml: the spin rate of each wheelset is a DOF
suspension:           # the PRIMARY suspension: per axle box, between a wheelset and its bogie frame
  a: 1.074            # semi-wheelbase of the bogie [m] [C72/TJ94] (b = 1.074 m)
  b_s: 0.620          # lateral semi-spacing of the primary springs [m] [C72/TJ94] (d1 = 0.620 m)
  h_s: 0.10           # frame-side attachment height above the axle centre [m] (ASSUMPTION)
  k_x: 3.646e6        # longitudinal stiffness per axle box [N/m] [C72/TJ94] (k2)
  k_y: 1.823e6        # lateral stiffness per axle box [N/m] [C72/TJ94] (k1)
  k_z: 1.2e6          # vertical stiffness per axle box [N/m] (ASSUMPTION: the [IW98] coach's)
  c_x: 0.0            # longitudinal damping per axle box [N s/m] [C72/TJ94] (none)
  c_y: 0.0            # lateral damping per axle box [N s/m] [C72/TJ94] (none)
  c_z: 1.5e4          # vertical damping per axle box [N s/m] (ASSUMPTION; the [IW98] coach has 4.0e3)
bogie:
  mass: 2918.0        # bogie frame mass [kg] [C72/TJ94]
  I_roll: 2.0e3       # frame roll inertia [kg m^2] (ASSUMPTION)
  I_pitch: 2.5e3      # frame pitch inertia [kg m^2] (ASSUMPTION; the [IW98] coach's frame has 1476)
  I_yaw: 6780.0       # frame yaw inertia [kg m^2] [C72/TJ94]
  h_cg: 0.60          # frame CoM height above rail top [m] (ASSUMPTION)
  a_b: 9.5            # semi bogie spacing [m] (ASSUMPTION: bogie centres 19 m apart, the [IW98] coach's)
  b_s: 0.680          # lateral semi-spacing of the secondary springs [m] [C72/TJ94] (d2 = 0.680 m)
  h_top: 1.00         # body-side attachment height above rail top [m] (ASSUMPTION)
  h_bottom: 0.80      # frame-side attachment height above rail top [m] (ASSUMPTION)
  k_x: 2.71e6         # longitudinal stiffness per side [N/m] at b_s: k6 of the published bogie model (its
                      # secondary yaw spring, 2 k6 b_s^2 = 2.51e6 N m/rad), as listed with [C72]'s values in the
                      # bifurcation studies of the bogie; ASSUMPTION until re-read from [C72]: not re-read here,
                      # its reading supported only by the reproduction of the published critical speed (above)
  k_y: 1.823e5        # lateral stiffness per side [N/m] [C72/TJ94] (k4)
  k_z: 4.0e5          # vertical stiffness per side [N/m] (ASSUMPTION; the [IW98] coach has 4.3e5)
  c_x: 0.0            # longitudinal damping per side [N s/m] (ASSUMPTION)
  c_y: 2.0e4          # lateral damping per side [N s/m] [C72/TJ94] (D1)
  c_z: 2.0e4          # vertical damping per side [N s/m] (ASSUMPTION: the [IW98] coach's)
  k_yaw: 0.0          # yaw stiffness body - frame [N m/rad] (none besides k_x above at +-b_s)
  c_yaw: 0.0          # yaw damping body - frame [N m s/rad] (none in [C72])
