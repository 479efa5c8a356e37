# The paper's simulated results of figure 10 (the observations of paper_fig10.yaml, unchanged),
# fitted with every discrete modelling choice the paper leaves open as an alternative, each
# combination given the same search: the actuation mode (absolute, relative), the servo model
# (ideal, or the rate-limited fit of make fit-servo) and the contact layout (one contact at each
# link centre as in the paper's model, or the two wheels per module of configs/body/wheels.yaml,
# 40 mm track): 8 alternatives; and the contact points shifted along the link by a free
# distance. Not used by `make calibrate` (the shipped paper-calibrated set is fitted to
# paper_fig10.yaml); run it with make calibrate's flags (CALIBRATE_FLAGS in the Makefile) and an
# --out of its own:
#   undulate calibrate --targets configs/targets/paper_fig10_alternatives.yaml <CALIBRATE_FLAGS> \
#     --out results/make/calibrate-alternatives
# (about 3.5 hours on 2 cores from an empty point store, estimated from the shipped fit's
# evaluation counts, not measured: docs/calibration.md, Cost).
#
# The damping definition needs no parameter of its own: b = 2 zeta sqrt(k I) depends on zeta and
# the inertia I only through zeta sqrt(I), so the free damping ratio (0.01-2 at I = 6e-7 kg m^2)
# already spans the link-inertia definition (I = 7.25e-6 kg m^2: the paper-estimate ratio 0.1
# there is 0.35 at 6e-7); a free inertia beside it would be a null direction of the fit.
description: "Figure 10's simulated grid optima and best uniform bodies, fitted over every open modelling choice (actuation mode, servo model, contact layout)"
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
# What it fits: paper_fig10.yaml's parameters (both friction plateaus of each substrate, one
# damping ratio, beta), and the contact points' shift along the link axis, towards the head
# (bounds: 10 mm towards the tail to 25 mm towards the head, within half the 57.4 mm link;
# the issue's scan moved the axle 0-20 mm). The layouts are given as lists, not as
# `body: [default, wheels]`, so that the shift has a contact to move in both.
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
  - {name: contact_shift_m, paths: [body.contacts.*.along_m], low: -0.01, high: 0.025,
     scale: linear, initial: 0.0}
alternatives:
  # the actuation mode: the paper's prescribed head angle (absolute), or the joint angle the
  # physical servo sets, relative to link 4 (relative)
  actuation.mode: [absolute, relative]
  # the servo: following the command exactly (the paper's model), or the micro servo's first-order
  # loop with a slew-rate limit (time constant and rate fitted by make fit-servo, parameters.md §4)
  actuation.servo:
    - {model: ideal}
    - {model: rate_limited, time_constant_s: 0.0093, max_rate_rad_s: 18.6}
  # the contact layout: one contact at the link centre (the paper's model), or two wheels on
  # one axle across the link, 40 mm apart, half the weight each (configs/body/wheels.yaml)
  body.contacts:
    - [{along_m: 0.0, across_m: 0.0, share: 1.0}]
    - [{along_m: 0.0, across_m: 0.02, share: 0.5}, {along_m: 0.0, across_m: -0.02, share: 0.5}]
