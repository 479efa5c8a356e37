# Calibrated substrate cloth: fitted by undulate calibrate to paper_fig10.yaml (actuation.mode=absolute): mu_t_inf[cardboard]=0.0648088, mu_t_inf[cloth]=0.0292003, mu_t_inf[panel]=0.0645228, mu_t_inf[pomc]=0.181045, mu_n_inf[cardboard]=0.993899, mu_n_inf[cloth]=0.436675, mu_n_inf_ge1[panel]=1.34127, mu_n_inf_ge1[pomc]=1.00137, damping_ratio=0.200073, beta=6.2397
name: cloth
description: Cloth (woven textile) laid flat.
normal:
  law: exp_plateau
  mu0: 0.45
  mu_inf: 0.4366751549391779
  v_c_m_s: 0.02
  source: fitted
  uncertainty:
    mu_inf: 0.0387
tangential:
  law: exp_plateau
  mu0: 0.035
  mu_inf: 0.02920031718805481
  v_c_m_s: 0.005
  source: fitted
  uncertainty:
    mu_inf: 0.00217
eps_m2_s2: 0.001
eps_source: published
provenance:
  source: fitted
  note: 'fitted by undulate calibrate to paper_fig10.yaml (actuation.mode=absolute):
    mu_t_inf[cardboard]=0.0648088, mu_t_inf[cloth]=0.0292003, mu_t_inf[panel]=0.0645228,
    mu_t_inf[pomc]=0.181045, mu_n_inf[cardboard]=0.993899, mu_n_inf[cloth]=0.436675,
    mu_n_inf_ge1[panel]=1.34127, mu_n_inf_ge1[pomc]=1.00137, damping_ratio=0.200073,
    beta=6.2397'
  values: {}
  data_file: configs/targets/paper_fig10.yaml
  data_sha256: 241dea49375c19a7798bb9116d9853207acd3d4b333053411de1322c06153007
  created_by: .venv/bin/undulate calibrate --targets configs/targets/paper_fig10.yaml
    --n-starts 1 --max-nfev 10 --grid-rounds 2 --profile-points 2 --profile-se 2 --profile-max-nfev
    2 --n-jobs 2 --out results/make/calibrate
  fit_statistics:
    chi2: 856.1826048252237
    dof: 506.0
    n_residuals: 516.0
