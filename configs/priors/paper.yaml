# Priors over every value of paper-estimate that docs/parameters.md tags estimated (and eps,
# published but a regularisation with a large effect): a range, a distribution and a one-line
# reason each, and the discrete modelling choices with their weights. `undulate robustness`
# draws parameter vectors from them (scrambled Sobol, seeded) and evaluates every claim of the
# report at each (docs/robustness.md). Paths are config paths of an experiment, as `--set`
# takes them; `substrate:` limits a value to the points on that substrate. Speeds in m/s,
# coefficients dimensionless. The ranges are our judgement, not measurements: they say how
# little the paper pins down, and a measurement (docs/robustness.md) replaces a range by a value.
description: "paper-estimate's estimated values, each over the range we find plausible for the paper's robot"
set:
  body: wheels              # configs/body/wheels.yaml: two wheels per module; the layout is sampled below
parameters:
  # --- cardboard: every coefficient and characteristic speed is estimated (docs/parameters.md §5)
  - name: mu_n0.cardboard
    paths: [substrate.normal.mu0]
    substrate: cardboard
    low: 0.3
    high: 0.5
    reason: "normal coefficient at rest, estimated 0.45; kept below the plateau's range so that the normal law rises (published form)"
  - name: mu_n_inf.cardboard
    paths: [substrate.normal.mu_inf]
    substrate: cardboard
    low: 0.55
    high: 1.0
    reason: "normal plateau, estimated 0.85; below 1 (published), and sets the head-side and tail-side preferences (docs/parameters.md §8)"
  - name: v_c_n_m_s.cardboard
    paths: [substrate.normal.v_c_m_s]
    substrate: cardboard
    distribution: log-uniform
    low: 0.01
    high: 0.04
    reason: "speed at which the normal law reaches its plateau, estimated 0.02 m/s; a scale known to a factor of 2 at best"
  - name: mu_t0.cardboard
    paths: [substrate.tangential.mu0]
    substrate: cardboard
    distribution: log-uniform
    low: 0.021
    high: 0.039
    reason: "tangential coefficient at rest, estimated 0.03; known to about 30 %: chosen to put speeds in the paper's 20-35 mm/s, and speed scales as mu_t^-1.1 (docs/parameters.md §8)"
  - name: mu_t_inf.cardboard
    paths: [substrate.tangential.mu_inf]
    substrate: cardboard
    distribution: log-uniform
    low: 0.042
    high: 0.078
    reason: "tangential plateau, estimated 0.06; known to about 30 % for the same reason as mu_t0, and kept at or above the rest value's range (a rising law)"
  - name: v_c_t_m_s.cardboard
    paths: [substrate.tangential.v_c_m_s]
    substrate: cardboard
    distribution: log-uniform
    low: 0.025
    high: 0.1
    reason: "long: the tangential law still rises at the tested speeds (published); estimated 50 mm/s, known to a factor of 2 at best"
  # --- cloth: every coefficient and characteristic speed is estimated (docs/parameters.md §5)
  - name: mu_n0.cloth
    paths: [substrate.normal.mu0]
    substrate: cloth
    low: 0.3
    high: 0.5
    reason: "normal coefficient at rest, estimated 0.45; kept below the plateau's range so that the normal law rises (published form)"
  - name: mu_n_inf.cloth
    paths: [substrate.normal.mu_inf]
    substrate: cloth
    low: 0.55
    high: 1.0
    reason: "normal plateau, estimated 0.9; below 1 (published), and sets the head-side and tail-side preferences (docs/parameters.md §8)"
  - name: v_c_n_m_s.cloth
    paths: [substrate.normal.v_c_m_s]
    substrate: cloth
    distribution: log-uniform
    low: 0.01
    high: 0.04
    reason: "speed at which the normal law reaches its plateau, estimated 0.02 m/s; a scale known to a factor of 2 at best"
  - name: mu_t0.cloth
    paths: [substrate.tangential.mu0]
    substrate: cloth
    distribution: log-uniform
    low: 0.025
    high: 0.04
    reason: "tangential coefficient at rest, estimated 0.035; known to about 30 %: chosen to put speeds in the paper's 20-35 mm/s, and speed scales as mu_t^-1.1 (docs/parameters.md §8)"
  - name: mu_t_inf.cloth
    paths: [substrate.tangential.mu_inf]
    substrate: cloth
    distribution: log-uniform
    low: 0.04
    high: 0.06
    reason: "tangential plateau, estimated 0.045; known to about 30 % for the same reason as mu_t0, and kept at or above the rest value's range (a rising law)"
  - name: v_c_t_m_s.cloth
    paths: [substrate.tangential.v_c_m_s]
    substrate: cloth
    distribution: log-uniform
    low: 0.0025
    high: 0.01
    reason: "short: the tangential law reaches its plateau on cloth (published); estimated 5 mm/s, known to a factor of 2 at best"
  # --- panel: every coefficient and characteristic speed is estimated (docs/parameters.md §5)
  - name: mu_n0.panel
    paths: [substrate.normal.mu0]
    substrate: panel
    low: 0.4
    high: 0.7
    reason: "normal coefficient at rest, estimated 0.55; kept below the plateau's range so that the normal law rises (published form)"
  - name: mu_n_inf.panel
    paths: [substrate.normal.mu_inf]
    substrate: panel
    low: 1.0
    high: 1.4
    reason: "normal plateau, estimated 1.1; at or above 1 (published), and sets the head-side and tail-side preferences (docs/parameters.md §8)"
  - name: v_c_n_m_s.panel
    paths: [substrate.normal.v_c_m_s]
    substrate: panel
    distribution: log-uniform
    low: 0.01
    high: 0.04
    reason: "speed at which the normal law reaches its plateau, estimated 0.02 m/s; a scale known to a factor of 2 at best"
  - name: mu_t0.panel
    paths: [substrate.tangential.mu0]
    substrate: panel
    distribution: log-uniform
    low: 0.0245
    high: 0.0455
    reason: "tangential coefficient at rest, estimated 0.035; known to about 30 %: chosen to put speeds in the paper's 20-35 mm/s, and speed scales as mu_t^-1.1 (docs/parameters.md §8)"
  - name: mu_t_inf.panel
    paths: [substrate.tangential.mu_inf]
    substrate: panel
    distribution: log-uniform
    low: 0.049
    high: 0.091
    reason: "tangential plateau, estimated 0.07; known to about 30 % for the same reason as mu_t0, and kept at or above the rest value's range (a rising law)"
  - name: v_c_t_m_s.panel
    paths: [substrate.tangential.v_c_m_s]
    substrate: panel
    distribution: log-uniform
    low: 0.025
    high: 0.1
    reason: "long: the tangential law still rises at the tested speeds (published); estimated 50 mm/s, known to a factor of 2 at best"
  # --- pomc: every coefficient and characteristic speed is estimated (docs/parameters.md §5)
  - name: mu_n0.pomc
    paths: [substrate.normal.mu0]
    substrate: pomc
    low: 0.45
    high: 0.75
    reason: "normal coefficient at rest, estimated 0.6; kept below the plateau's range so that the normal law rises (published form)"
  - name: mu_n_inf.pomc
    paths: [substrate.normal.mu_inf]
    substrate: pomc
    low: 1.0
    high: 1.4
    reason: "normal plateau, estimated 1.2; at or above 1 (published), and sets the head-side and tail-side preferences (docs/parameters.md §8)"
  - name: v_c_n_m_s.pomc
    paths: [substrate.normal.v_c_m_s]
    substrate: pomc
    distribution: log-uniform
    low: 0.01
    high: 0.04
    reason: "speed at which the normal law reaches its plateau, estimated 0.02 m/s; a scale known to a factor of 2 at best"
  - name: mu_t0.pomc
    paths: [substrate.tangential.mu0]
    substrate: pomc
    distribution: log-uniform
    low: 0.0245
    high: 0.0455
    reason: "tangential coefficient at rest, estimated 0.035; known to about 30 %: chosen to put speeds in the paper's 20-35 mm/s, and speed scales as mu_t^-1.1 (docs/parameters.md §8)"
  - name: mu_t_inf.pomc
    paths: [substrate.tangential.mu_inf]
    substrate: pomc
    distribution: log-uniform
    low: 0.049
    high: 0.091
    reason: "tangential plateau, estimated 0.07; known to about 30 % for the same reason as mu_t0, and kept at or above the rest value's range (a rising law)"
  - name: v_c_t_m_s.pomc
    paths: [substrate.tangential.v_c_m_s]
    substrate: pomc
    distribution: log-uniform
    low: 0.025
    high: 0.1
    reason: "long: the tangential law still rises at the tested speeds (published); estimated 50 mm/s, known to a factor of 2 at best"
  # --- every substrate
  - name: eps_m2_s2
    paths: [substrate.eps_m2_s2]
    distribution: log-uniform
    low: 3.0e-4
    high: 3.0e-3
    reason: "published 1e-3 (m/s)^2, but a regularisation that cannot be measured and moves speeds strongly (9.9 to 37 mm/s from 1e-4 to 1e-2): a factor of about 3 either side"
  # --- joints: b = 2 zeta sqrt(k I) on every joint (docs/model.md §4)
  - name: damping_ratio
    rule: damping_ratio
    distribution: log-uniform
    low: 0.03
    high: 0.3
    reason: "assumed 0.1 without free-decay data; a factor of about 3 either side, from a lightly to a strongly damped elastomer"
  - name: damping_inertia_kg_m2
    rule: damping_inertia
    distribution: log-uniform
    low: 6.0e-7
    high: 7.25e-6
    reason: "the inertia the ratio is defined with: the 2 g, 30 mm specimen's (6e-7 kg m^2, the shipped choice) up to a link's (7.25e-6 kg m^2): which one the joint sees is not known"
  # --- drive
  - name: beta
    paths: [actuation.waveform.beta]
    distribution: log-uniform
    low: 1.0
    high: 10.0
    reason: "flatness of the trapezoid, estimated 3 by eye; from almost a sine (1) to almost a square (10), the calibration's 6.2 inside"
  # --- body
  - name: head_mass_share
    rule: head_mass_share
    low: 0.2
    high: 0.4
    reason: "the head module carries the servo: from the paper's uniform split (1/5 of the mass) to a head of 40 % (52.8 g)"
  - name: wheel_track_m
    paths: [body.contacts.0.across_m, body.contacts.1.across_m]
    factors: [0.5, -0.5]
    low: 0.0
    high: 0.045
    reason: "distance between a module's two wheels, not published: 0 (friction at the centre, the default body) up to the 50 mm module's width less a wheel"
  - name: axle_shift_m
    paths: [body.contacts.0.along_m, body.contacts.1.along_m]
    low: -0.005
    high: 0.02
    reason: "the axle's position along the module, towards the head, not published: taken at the centre; a few mm behind to 20 mm ahead, inside the 57.4 mm link"
choices:
  - name: actuation_mode
    reason: "the paper's coordinates prescribe the head link's world angle (absolute, derived); the robot's servo turns the head relative to link 4 (relative): weighted 2:1 for the paper's description"
    options:
      - name: absolute
        weight: 2
        set: {actuation.mode: absolute}
      - name: relative
        weight: 1
        set: {actuation.mode: relative}
  - name: servo
    reason: "the paper's model follows the command exactly (ideal); a micro servo is rate-limited (fitted by make fit-servo, docs/parameters.md §4): weighted 2:1 for the paper's model"
    options:
      - name: ideal
        weight: 2
      - name: rate_limited
        weight: 1
        set:
          actuation.servo: {model: rate_limited, time_constant_s: 0.0093, max_rate_rad_s: 18.6}
