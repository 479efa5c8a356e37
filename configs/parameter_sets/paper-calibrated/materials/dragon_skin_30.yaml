# Calibrated material dragon_skin_30: fitted by undulate calibrate to paper_fig10.yaml (actuation.mode=absolute): mu_t_inf[cardboard]=0.0648088, mu_t_inf[cloth]=0.0292003, mu_t_inf[panel]=0.0645228, mu_t_inf[pomc]=0.181045, mu_n_inf[cardboard]=0.993899, mu_n_inf[cloth]=0.436675, mu_n_inf_ge1[panel]=1.34127, mu_n_inf_ge1[pomc]=1.00137, damping_ratio=0.200073, beta=6.2397
name: dragon_skin_30
label: 2
stiffness_N_m_per_rad: 0.017
damping_N_m_s_per_rad: 4.0412823921043816e-05
stiffness_source: published
damping_source: fitted
uncertainty:
  damping_N_m_s_per_rad: 1.13e-05
provenance:
  source: fitted
  note: 'fitted by undulate calibrate to paper_fig10.yaml (actuation.mode=absolute):
    mu_t_inf[cardboard]=0.0648088, mu_t_inf[cloth]=0.0292003, mu_t_inf[panel]=0.0645228,
    mu_t_inf[pomc]=0.181045, mu_n_inf[cardboard]=0.993899, mu_n_inf[cloth]=0.436675,
    mu_n_inf_ge1[panel]=1.34127, mu_n_inf_ge1[pomc]=1.00137, damping_ratio=0.200073,
    beta=6.2397'
  values:
    label: derived
  data_file: configs/targets/paper_fig10.yaml
  data_sha256: 241dea49375c19a7798bb9116d9853207acd3d4b333053411de1322c06153007
  created_by: .venv/bin/undulate calibrate --targets configs/targets/paper_fig10.yaml
    --n-starts 1 --max-nfev 10 --grid-rounds 2 --profile-points 2 --profile-se 2 --profile-max-nfev
    2 --n-jobs 2 --out results/make/calibrate
  fit_statistics:
    chi2: 856.1826048252237
    dof: 506.0
    n_residuals: 516.0
