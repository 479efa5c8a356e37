# The paper's simulated results (Yaqoob et al. 2023, J. R. Soc. Interface 20: 20230330): the
# stiffness-grid optimum of each substrate and its speed (figure 10 and its caption), that it is
# the optimum of the grid (orderings against every other body of the 125-body grid: than: grid),
# and the best uniform body (figure 10 caption; figure 8 and its text), as orderings against the
# other four uniform bodies. Used by `make calibrate` to fit the paper-calibrated parameter set.
# Numbers are as printed.
#
# sigma_mm_s of the speeds: the paper gives no uncertainty for its simulated speeds; 1 mm/s
# (about 4 %) is our tolerance for reproducing them. The orderings are hinge residuals on the
# relative speed difference (the difference over the mean of the two speeds): zero when the
# optimum is at least as fast, one unit per 2 % of violation (0.5 mm/s at 25 mm/s). Relative,
# so that a fit cannot repair orderings by slowing every body of a substrate, which absolute
# margins in mm/s allow.
description: "Simulated grid optima, their speeds and the best uniform bodies (figure 10)"
source: "Yaqoob et al. 2023, J. R. Soc. Interface 20: 20230330, figure 10 and its caption"
observations:
  # cardboard: optimum (3, 5, 4), 23.78 mm/s; best uniform (4, 4, 4)
  - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 23.78, sigma_mm_s: 1.0,
     label: "cardboard optimum speed", source: "figure 10 (simulated maximum speed)"}
  - {kind: order, substrate: cardboard, faster: [3, 5, 4], than: grid,
     margin_fraction: 0.0, sigma_fraction: 0.02, label: "cardboard grid optimum",
     source: "figure 10: [3, 5, 4] is the optimum of the 125-body grid"}
  - {kind: order, substrate: cardboard, faster: [4, 4, 4], than: [[1, 1, 1], [2, 2, 2], [3, 3, 3], [5, 5, 5]],
     margin_fraction: 0.0, sigma_fraction: 0.02, label: "cardboard best uniform",
     source: "figure 10 caption and figure 8: best uniform body [4, 4, 4]"}
  # cloth: optimum (5, 5, 3), 23.6 mm/s; best uniform (3, 3, 3)
  - {kind: speed, substrate: cloth, joints: [5, 5, 3], value_mm_s: 23.6, sigma_mm_s: 1.0,
     label: "cloth optimum speed", source: "figure 10 (simulated maximum speed)"}
  - {kind: order, substrate: cloth, faster: [5, 5, 3], than: grid,
     margin_fraction: 0.0, sigma_fraction: 0.02, label: "cloth grid optimum",
     source: "figure 10: [5, 5, 3] is the optimum of the 125-body grid"}
  - {kind: order, substrate: cloth, faster: [3, 3, 3], than: [[1, 1, 1], [2, 2, 2], [4, 4, 4], [5, 5, 5]],
     margin_fraction: 0.0, sigma_fraction: 0.02, label: "cloth best uniform",
     source: "figure 10 caption and figure 8: best uniform body [3, 3, 3]"}
  # panel: optimum (3, 5, 4), 28.2 mm/s; best uniform (3, 3, 3)
  - {kind: speed, substrate: panel, joints: [3, 5, 4], value_mm_s: 28.2, sigma_mm_s: 1.0,
     label: "panel optimum speed", source: "figure 10 (simulated maximum speed)"}
  - {kind: order, substrate: panel, faster: [3, 5, 4], than: grid,
     margin_fraction: 0.0, sigma_fraction: 0.02, label: "panel grid optimum",
     source: "figure 10: [3, 5, 4] is the optimum of the 125-body grid"}
  - {kind: order, substrate: panel, faster: [3, 3, 3], than: [[1, 1, 1], [2, 2, 2], [4, 4, 4], [5, 5, 5]],
     margin_fraction: 0.0, sigma_fraction: 0.02, label: "panel best uniform",
     source: "figure 10 caption and figure 8: best uniform body [3, 3, 3]"}
  # pomc: optimum (4, 5, 3), 33.74 mm/s; best uniform (3, 3, 3)
  - {kind: speed, substrate: pomc, joints: [4, 5, 3], value_mm_s: 33.74, sigma_mm_s: 1.0,
     label: "pomc optimum speed", source: "figure 10 (simulated maximum speed)"}
  - {kind: order, substrate: pomc, faster: [4, 5, 3], than: grid,
     margin_fraction: 0.0, sigma_fraction: 0.02, label: "pomc grid optimum",
     source: "figure 10: [4, 5, 3] is the optimum of the 125-body grid"}
  - {kind: order, substrate: pomc, faster: [3, 3, 3], than: [[1, 1, 1], [2, 2, 2], [4, 4, 4], [5, 5, 5]],
     margin_fraction: 0.0, sigma_fraction: 0.02, label: "pomc best uniform",
     source: "figure 10 caption and figure 8: best uniform body [3, 3, 3]"}
# What `make calibrate` fits (bounds: physically plausible ranges, not tuned to the answer):
# both friction plateaus of each substrate, the tangential mu_t_inf and the normal mu_n_inf (the
# normal one below 1 on cardboard and cloth and at or above 1 on panel and POMC, as published;
# at most 1.6), one damping ratio for every material (b = 2 zeta sqrt(k I), I = 6e-7 kg m^2 as
# in paper-estimate) and the waveform sharpness beta; initial values are paper-estimate's.
parameters:
  - {name: mu_t_inf, paths: [substrate.tangential.mu_inf], low: 0.01, high: 0.3, scale: log,
     per_substrate: true}
  - {name: mu_n_inf, paths: [substrate.normal.mu_inf], low: 0.3, high: 1.0, scale: log,
     per_substrate: true, substrates: [cardboard, cloth]}
  - {name: mu_n_inf_ge1, paths: [substrate.normal.mu_inf], low: 1.0, high: 1.6, scale: log,
     per_substrate: true, substrates: [panel, pomc]}
  - {name: damping_ratio, damping_ratio: {specimen_inertia_kg_m2: 6.0e-7}, low: 0.01,
     high: 2.0, scale: log}
  - {name: beta, paths: [actuation.waveform.beta], low: 0.3, high: 20.0, scale: log}
# the servo model: the paper's prescribed head angle, or the physical servo's joint angle
alternatives:
  actuation.mode: [absolute, relative]
