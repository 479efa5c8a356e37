# Drive-frequency sweep (the paper's figures 12 and 13).
substrates: [cardboard, panel]
omega:
  start_rad_s: 1.0
  stop_rad_s: 50.0
  step_rad_s: 0.66          # 75 frequencies from 1 to 50 rad/s
joint_sets:                 # stiffness distributions (tail -> head); default: the five uniform bodies
  - [1, 1, 1]               # add e.g. [3, 5, 4] and [5, 1, 5] to compare non-uniform bodies
  - [2, 2, 2]
  - [3, 3, 3]
  - [4, 4, 4]
  - [5, 5, 5]
actuation: default        # omega is replaced by each grid value
body: default             # configs/body/default.yaml, or a path
gravity_m_s2: 9.81        # [m/s^2]
protocol:
  stop: converged         # until the window speed is inside the budget (docs/model.md §7)
  n_avg: 5                # periods in the averaging window (estimated)
  samples_per_period: 100 # output samples per period
  convergence_tol: 0.01   # max relative change of the last two per-period displacements [-]
solver:
  integrator: compiled    # compiled (numba loop) | solve_ivp (reference; LSODA, Radau, BDF)
  method: DOP853
  rtol: 1.0e-8
  atol: 1.0e-10           # on the SI state (m, rad, m/s, rad/s)
  max_wall_s: 120         # [s] time limit per run
provenance:
  source: estimated       # the run protocol and tolerances are our choices
  values:
    gravity_m_s2: published
    protocol.n_periods: estimated
    protocol.n_avg: estimated
    protocol.samples_per_period: estimated
    protocol.convergence_tol: estimated
    solver.rtol: estimated
    solver.atol: estimated
    solver.max_wall_s: estimated
    omega.start_rad_s: published
    omega.stop_rad_s: published
    omega.step_rad_s: published
