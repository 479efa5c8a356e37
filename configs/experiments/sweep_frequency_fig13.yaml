# Drive-frequency sweep of two non-uniform bodies (the paper's figure 13): backs the README's claim
# that (3,5,4) keeps at least half its top speed over a much wider band than (5,1,5).
# Run it with `make freq-bodies` (2 substrates x 2 bodies x 75 frequencies).
substrates: [cardboard, panel]
omega:
  start_rad_s: 1.0
  stop_rad_s: 50.0
  step_rad_s: 0.66          # 75 frequencies from 1 to 50 rad/s
joint_sets:                 # stiffness distributions (tail -> head)
  - [3, 5, 4]
  - [5, 1, 5]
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
