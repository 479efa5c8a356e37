# A longer robot: 7 links, a heavier head module, joints chosen by name and by label.
# Run it with:  undulate simulate --config examples/experiments/seven_links.yaml
substrate: pomc
joints: [dragon_skin_30, 3, 5, 5, 4]   # 5 passive joints, tail -> head (names or labels)
actuation: default                      # configs/actuation/default.yaml
body:
  n_links: 7
  link_lengths_m: [0.0574, 0.0574, 0.0574, 0.0574, 0.0574, 0.0574, 0.0574]
  link_masses_kg: [0.0264, 0.0264, 0.0264, 0.0264, 0.0264, 0.0264, 0.0400]  # servo module heavier
  # link_inertias_kg_m2 omitted: uniform rod m l^2 / 12 per link
  provenance:
    source: estimated
    note: "illustrative body, not a measured robot"
    values:
      n_links: estimated
      link_lengths_m: estimated
      link_masses_kg: estimated
      link_inertias_kg_m2: estimated  # filled in: uniform rod
protocol:
  stop: converged         # until the window speed is inside the budget (docs/model.md §7)
  n_avg: 5
  samples_per_period: 100
provenance:
  source: estimated
  values:
    protocol.stop: estimated
    protocol.n_avg: estimated
    protocol.samples_per_period: estimated
