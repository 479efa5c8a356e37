# The paper's 5-module robot (shared/design/parameters.md).
n_links: 5
total_length_m: 0.287     # published (287 mm); split equally: 57.4 mm per link (estimated)
total_mass_kg: 0.132      # published (132 g); split equally: 26.4 g per link (estimated)
# link inertias default to the uniform rod m l^2 / 12 = 7.25e-6 kg m^2 (estimated)
provenance:
  source: published
  note: "totals published; uniform split and rod inertia estimated (the paper assumes uniform mass distribution)"
