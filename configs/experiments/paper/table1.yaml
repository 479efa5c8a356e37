# Table 1 of Yaqoob et al. 2023: our speeds at the paper's simulated optima and at its
# experimental optima on the robot, and the five uniform bodies the gains are measured against.
# Every point is a point of the figure 10 grid (reused by `undulate reproduce`).
substrates: [cardboard, cloth, panel, pomc]
omega:                      # one drive frequency: the paper's 15.7 rad/s
  start_rad_s: 15.7
  stop_rad_s: 15.7
  step_rad_s: 0.66
joint_sets:
  - [3, 5, 4]               # simulated optimum on cardboard and panel; experimental on POMC
  - [5, 5, 3]               # simulated and experimental optimum on cloth
  - [4, 5, 3]               # simulated optimum on POMC
  - [3, 4, 2]               # experimental optimum on cardboard
  - [4, 5, 2]               # experimental optimum on panel
  - [1, 1, 1]
  - [2, 2, 2]
  - [3, 3, 3]
  - [4, 4, 4]
  - [5, 5, 5]
actuation: default        # configs/actuation/default.yaml (omega 15.7 rad/s, published)
body: default             # configs/body/default.yaml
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
