# Head servo of the paper: amplitude and frequency as published; the paper shows a trapezoid-like
# command but gives no formula, so the tanh form and its sharpness beta are our estimates.
mode: absolute                  # head link angle prescribed (derived from "link angle 5 is actuated")
amplitude_rad: 0.4799655442984406  # 11 pi / 72 rad = 27.5 deg (published)
omega_rad_s: 15.7               # period 0.4 s (published)
waveform:
  shape: trapezoid              # tanh(beta sin wt) / tanh(beta): published shape, estimated formula
  beta: 3.0                     # sharpness (estimated)
provenance:
  source: estimated             # the least certain value (waveform formula, beta)
  note: "A and omega published; trapezoid formula and beta estimated"
  values:
    mode: derived               # the paper actuates link angle 5
    amplitude_rad: published
    omega_rad_s: published
    waveform.shape: estimated   # trapezoid shape published, tanh formula ours
    waveform.beta: estimated
