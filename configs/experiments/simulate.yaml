# Default single run: `undulate simulate` (make demo).
substrate: cardboard      # cardboard | cloth | panel | pomc, or a path to a substrate .yaml
joints: [3, 5, 4]         # passive joints tail -> head: stiffness labels, material names or paths
actuation: default        # configs/actuation/default.yaml, or a path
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
