# Calibrated substrate panel: fitted by undulate calibrate to paper_fig10.yaml (actuation.mode=absolute): mu_t_inf[cardboard]=0.0557861, mu_t_inf[cloth]=0.0274086, mu_t_inf[panel]=0.0712413, mu_t_inf[pomc]=0.3, mu_n_inf[cardboard]=0.928262, mu_n_inf[cloth]=0.410492, mu_n_inf_ge1[panel]=1.44525, mu_n_inf_ge1[pomc]=1, damping_ratio=0.0906866, beta=6.1977
name: panel
description: Plastic panel.
normal:
  law: exp_plateau
  mu0: 0.55
  mu_inf: 1.445253635424194
  v_c_m_s: 0.02
  source: fitted
  uncertainty:
    mu_inf: 1.34
tangential:
  law: exp_plateau
  mu0: 0.035
  mu_inf: 0.07124132448157137
  v_c_m_s: 0.05
  source: fitted
  uncertainty:
    mu_inf: 0.0777
eps_m2_s2: 0.001
eps_source: published
provenance:
  source: fitted
  note: 'fitted by undulate calibrate to paper_fig10.yaml (actuation.mode=absolute):
    mu_t_inf[cardboard]=0.0557861, mu_t_inf[cloth]=0.0274086, mu_t_inf[panel]=0.0712413,
    mu_t_inf[pomc]=0.3, mu_n_inf[cardboard]=0.928262, mu_n_inf[cloth]=0.410492, mu_n_inf_ge1[panel]=1.44525,
    mu_n_inf_ge1[pomc]=1, damping_ratio=0.0906866, beta=6.1977'
  values: {}
  data_file: configs/targets/paper_fig10.yaml
  data_sha256: 34307484fc20771225230d186dc52dc9498c58f6bee682209447ae207c3a5038
  created_by: .venv/bin/undulate calibrate --targets configs/targets/paper_fig10.yaml
    --n-starts 1 --max-nfev 10 --grid-rounds 2 --profile-points 2 --profile-se 2 --profile-max-nfev
    2 --n-jobs 2 --out results/make/calibrate
  fit_statistics:
    chi2: 1329.883302799016
    dof: 506.0
    n_residuals: 516.0
