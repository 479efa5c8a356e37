# The physical servo: an internal torque between links N-1 and N (joint angle prescribed).
mode: relative
amplitude_rad: 0.4799655442984406  # 11 pi / 72 rad = 27.5 deg (published)
omega_rad_s: 15.7               # [rad/s] (published)
waveform:
  shape: trapezoid
  beta: 3.0                     # (estimated)
provenance:
  source: estimated
  note: "relative mode is an alternative to the paper's absolute actuation"
  values:
    mode: estimated             # our alternative, not the paper's model
    amplitude_rad: published
    omega_rad_s: published
    waveform.shape: estimated
    waveform.beta: estimated
