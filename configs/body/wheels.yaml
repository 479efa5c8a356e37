# The paper's 5-module robot on its wheels: each module rides on two wheels on one axle across
# the link, so friction acts at the two wheel contacts, not at the link centre (docs/model.md
# §5.1). Length and mass as in default.yaml; the wheel layout is not published, every contact
# value is our estimate. Use it with `--set body=wheels`.
n_links: 5
total_length_m: 0.287     # published (287 mm); split equally: 57.4 mm per link (estimated)
total_mass_kg: 0.132      # published (132 g); split equally: 26.4 g per link (estimated)
# link inertias default to the uniform rod m l^2 / 12 = 7.25e-6 kg m^2 (estimated)
contacts:                 # one layout for every module, in the link frame from its centre
  - along_m: 0.0          # estimated: the axle taken under the module's centre (not published)
    across_m: 0.02        # estimated: left wheel near the side of the 50 mm module (40 mm track)
    share: 0.5            # estimated: the module is symmetric about its axis, half its weight
    source: estimated
  - along_m: 0.0          # estimated: the same axle
    across_m: -0.02       # estimated: right wheel, mirror of the left one
    share: 0.5            # estimated: the other half of the weight
    source: estimated
provenance:
  source: estimated         # the least certain values (the wheel layout, the per-link split)
  values:
    n_links: published
    total_length_m: published
    total_mass_kg: published
    link_lengths_m: estimated       # filled in: equal split
    link_masses_kg: estimated       # filled in: equal split
    link_inertias_kg_m2: estimated  # filled in: uniform rod
  note: "totals published; uniform split, rod inertia and the wheel layout (40 mm track, axle at the module centre, equal loads) estimated"
