# Best-known optima (issue 12): every route x IDZ cell of route.idz_runs from several starts, nested:
# IDZ 3 from y1 and y2; IDZ 2 from y1, y2 and the IDZ 3 optimum; IDZ 1 from y1, y2 and the IDZ 2
# optimum (degree 6: IDZ 2 from y1, y2). The best-known optimum of a cell is the best over its starts,
# so QF(IDZ 1) <= QF(IDZ 2) <= QF(IDZ 3) by construction (the tighter optimum is a start).
# Jobs run in stages of their dependency depth (pipeline/all.py); results in results/best/.
# Routes 2, 4 and 6 are the optimisation problems of routes 1, 3 and 5 (the paper's pairs differ only in
# the initial curve, and best starts from both y1 and y2): computed once, on routes 1, 3, 5, and the
# report gives all 16 cells (pipeline.report.best_frame, column computed_on).
name: best
routes: [route1, route3, route5]
optimise: true
baselines: [initial, parabola3]
starts: [y1, y2]
nested: true
# more starts per cell: each stored paper-method optimum of the same optimisation problem
# (results/paper; two per cell, as routes 2/4/6 are routes 1/3/5 from the other initial curve), made
# feasible where the penalty method ended off the demand and polished by the same method, so a
# best-known optimum is no worse than a paper-method optimum that meets the demand. Added where
# results/paper holds those optima (make all runs paper first); a cell without them gets none.
polish_from: [paper]
# every job: COBYQA over the exact feasible set with its restart check (docs/optimise.md, "Default
# method of best": fewest simulations on the real cells while converging); a job whose restart check
# still gains >= 0.1 % goes on from its optimum (job.rounds: at most 3 optimisations in a row), each
# round at most i_lim = 400 simulations with no automatic restart (the next round is the restart), so
# a job uses at most 3 x (400 + restart_budget 40) = 1320
overrides: [optimiser=cobyqa, job.rounds=3, optimiser.i_lim=400, optimiser.max_restarts=0]
quick_overrides: [optimiser.i_lim=12, optimiser.max_restarts=0, optimiser.restart_budget=8]
job_overrides: null
