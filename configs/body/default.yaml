# The paper's 5-module robot. Length and mass are published totals; the paper assumes a uniform
# mass distribution but lists no per-link values, so the equal split is our estimate.
n_links: 5
total_length_m: 0.287     # published (287 mm); split equally: 57.4 mm per link (estimated)
total_mass_kg: 0.132      # published (132 g); split equally: 26.4 g per link (estimated)
# link inertias default to the uniform rod m l^2 / 12 = 7.25e-6 kg m^2 (estimated)
provenance:
  source: estimated         # the least certain value (the per-link split)
  values:
    n_links: published
    total_length_m: published
    total_mass_kg: published
    link_lengths_m: estimated       # filled in: equal split
    link_masses_kg: estimated       # filled in: equal split
    link_inertias_kg_m2: estimated  # filled in: uniform rod
  note: "totals published; uniform split and rod inertia estimated (the paper assumes uniform mass distribution)"
