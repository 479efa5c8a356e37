# Substrate 'panel' of the paper-estimate parameter set (the paper's fitted friction curves are not
# available).
# Law forms are published; every number is ESTIMATED (chosen so that simulated speeds fall in
# the paper's 20-35 mm/s range). Speeds in m/s, friction coefficients dimensionless.
name: panel
description: "Plastic panel."
normal:                 # exponential plateau (published form)
  law: exp_plateau
  mu0: 0.55             # [-] at zero speed (estimated)
  mu_inf: 1.1          # [-] plateau (estimated; at or above 1 is published)
  v_c_m_s: 0.02        # [m/s] characteristic speed (estimated)
  source: estimated
tangential:             # rises with speed (published shape)
  law: exp_plateau
  mu0: 0.035            # [-] (estimated)
  mu_inf: 0.07         # [-] (estimated)
  v_c_m_s: 0.05        # [m/s] (estimated)
  source: estimated
eps_m2_s2: 1.0e-3       # [(m/s)^2] sign regularisation (published)
eps_source: published
provenance:
  source: estimated
  note: "paper-estimate set; fitted friction curves of the paper's supplement are not available"
