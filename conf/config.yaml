# Root config of tcsim. Every group is a folder beside this file; every
# physical parameter carries its unit and source in the group file.
# Schemas: pipeline/engine/schema.py (GROUP_SCHEMAS); docs/pipeline.md explains the keys.
defaults:
  - route: route1
  - demand: idz1
  - initial: route
  - solver: default         # before vehicle: a vehicle set may name its own solver set (tcsim/params/vehicle/
                            # cooperrider.yaml), and Hydra applies such an override only to a group above it
  - vehicle: hsfv1          # MODEL.md's hsfv1 with c_y = 45 kN s/m per corner and free-rolling spin (ASSUMPTION; the literal set, vehicle=hsfv1_literal, hunts at the route speeds: docs/dynamics.md, Stability)
  - track: flexible
  - contact: s1002_uic60
  - optimiser: powell
  - model: simulation       # simulation (the vehicle-track simulation) | surrogate (fast stand-in for pipeline tests)
  - experiment: paper
  - override hydra/launcher: joblib   # `tcsim run -m ...` fans out with joblib
  - _self_

# What one run (tcsim run) does; make all enumerates these per job.
job:
  task: optimise            # optimise | simulate
  curve: initial            # task=simulate: initial | parabola3 | bloss | cosine | sine | helmert | viennese
  rounds: 1                 # task=optimise: at most this many optimisations in a row, each from the last optimum
                            # while it is not converged (experiment best: 3)

# quick=true: the experiment's quick_overrides (a small evaluation limit) are
# added to every job and results go to results/quick/ (make quick).
quick: false

# How a batch runs. Not part of a job's config hash: changing these never
# re-runs a finished job.
runtime:
  results_dir: results      # results/<experiment>/ below this (relative to the working directory)
  n_jobs: -1                # parallel workers for make all (-1: every core)
  progress: true            # tqdm bar (jobs, live evaluations per second)
  executor: joblib          # joblib | serial | submitit_local | submitit_slurm | dask
  slurm: {}                 # extra submitit SLURM options, e.g. {slurm_partition: cpu, timeout_min: 120}
  dask:
    address: ""             # executor=dask: scheduler address (tcp://host:8786); "" = a LocalCluster of n_jobs processes

hydra:
  searchpath:               # the groups vehicle, track, contact and solver: the parameter sets shipped with tcsim
    - pkg://tcsim.params    # (tcsim/params/<group>/<name>.yaml, also read by tcsim.load_system without Hydra)
  run:
    dir: ${runtime.results_dir}/.hydra/run/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: ${runtime.results_dir}/.hydra/multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false
  callbacks:
    warm_caches:            # numba + contact-table caches warmed once before a sweep fans out
      _target_: pipeline.cli.run.WarmCaches
