# Head servo of the paper (shared/design/parameters.md).
mode: absolute                  # head link angle prescribed (derived from "link angle 5 is actuated")
amplitude_rad: 0.4799655442984406  # 11 pi / 72 rad = 27.5 deg (published)
omega_rad_s: 15.7               # period 0.4 s (published)
waveform:
  shape: trapezoid              # tanh(beta sin wt) / tanh(beta): published shape, estimated formula
  beta: 3.0                     # sharpness (estimated)
provenance:
  source: published
  note: "A and omega published; trapezoid formula and beta estimated"
