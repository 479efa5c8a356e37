# Calibrated material dragon_skin_10: fitted by undulate calibrate to paper_fig10.yaml (actuation.mode=absolute): mu_t_inf[cardboard]=0.0616312, mu_t_inf[cloth]=0.0632043, mu_t_inf[panel]=0.0675328, mu_t_inf[pomc]=0.1076, damping_ratio=0.0100018, beta=0.3
name: dragon_skin_10
label: 1
stiffness_N_m_per_rad: 0.0064
damping_N_m_s_per_rad: 1.2395835738304478e-06
stiffness_source: published
damping_source: fitted
uncertainty: null
provenance:
  source: fitted
  note: 'fitted by undulate calibrate to paper_fig10.yaml (actuation.mode=absolute):
    mu_t_inf[cardboard]=0.0616312, mu_t_inf[cloth]=0.0632043, mu_t_inf[panel]=0.0675328,
    mu_t_inf[pomc]=0.1076, damping_ratio=0.0100018, beta=0.3'
  values:
    label: derived
  data_file: configs/targets/paper_fig10.yaml
  data_sha256: 81286f12c05b8f6a750ef4fb0b8f3f91cd55c95abfa7c94a6a49f4fa4a57e56e
  created_by: .venv/bin/undulate calibrate --targets configs/targets/paper_fig10.yaml
    --n-starts 1 --max-nfev 8 --profile-points 2 --profile-se 2 --profile-max-nfev
    2 --n-jobs 2 --out results/make/calibrate
  fit_statistics:
    chi2: 807.6050366090385
    dof: 25.0
    n_residuals: 31.0
