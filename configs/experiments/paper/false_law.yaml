# The false-law test of Yaqoob et al. 2023 (section on table 1): the 40 combinations with
# k1 > k2 <= k3 on the panel, each against (3,5,4), at the paper's drive frequency.
# Every point is a point of the figure 10 grid (reused by `undulate reproduce`).
substrates: [panel]
omega:                      # one drive frequency: the paper's 15.7 rad/s
  start_rad_s: 15.7
  stop_rad_s: 15.7
  step_rad_s: 0.66
joint_sets:
  - [3, 5, 4]               # the reference: the law's optimum on the panel
  - [2, 1, 1]
  - [2, 1, 2]
  - [2, 1, 3]
  - [2, 1, 4]
  - [2, 1, 5]
  - [3, 1, 1]
  - [3, 1, 2]
  - [3, 1, 3]
  - [3, 1, 4]
  - [3, 1, 5]
  - [3, 2, 2]
  - [3, 2, 3]
  - [3, 2, 4]
  - [3, 2, 5]
  - [4, 1, 1]
  - [4, 1, 2]
  - [4, 1, 3]
  - [4, 1, 4]
  - [4, 1, 5]
  - [4, 2, 2]
  - [4, 2, 3]
  - [4, 2, 4]
  - [4, 2, 5]
  - [4, 3, 3]
  - [4, 3, 4]
  - [4, 3, 5]
  - [5, 1, 1]
  - [5, 1, 2]
  - [5, 1, 3]
  - [5, 1, 4]
  - [5, 1, 5]
  - [5, 2, 2]
  - [5, 2, 3]
  - [5, 2, 4]
  - [5, 2, 5]
  - [5, 3, 3]
  - [5, 3, 4]
  - [5, 3, 5]
  - [5, 4, 4]
  - [5, 4, 5]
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
