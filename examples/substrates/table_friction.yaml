# A substrate whose friction laws are measured curves: `law: table` takes (speed, mu) points,
# interpolated monotonically (PCHIP) and held constant beyond the last speed. Speeds in m/s,
# friction coefficients dimensionless, speeds strictly increasing.
# The numbers are illustrative (shaped like cardboard's curves), not a measurement: replace
# them with your own pulls, or fit a law with `undulate characterize friction`.
# Run it with:
#   undulate simulate --set substrate=examples/substrates/table_friction.yaml
name: table_friction
description: "Example of tabulated friction curves (illustrative values)."
normal:
  law: table
  speed_m_s: [0.0, 0.005, 0.01, 0.02, 0.04, 0.08, 0.16]
  mu:        [0.45, 0.54, 0.61, 0.70, 0.79, 0.84, 0.85]
  source: estimated
tangential:
  law: table
  speed_m_s: [0.0, 0.01, 0.02, 0.05, 0.10, 0.20]
  mu:        [0.030, 0.036, 0.040, 0.049, 0.056, 0.060]
  source: estimated
eps_m2_s2: 1.0e-3       # [(m/s)^2] sign regularisation (the paper's value)
eps_source: published
provenance:
  source: estimated
  note: "illustrative table in the format of a measured friction curve"
