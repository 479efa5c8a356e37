# Joint material 'Dragon Skin 10': stiffness from the paper's cantilever tests; damping is not published and
# is estimated as b = 2 zeta sqrt(k I) with zeta = 0.1 and a 2 g, 30 mm specimen.
name: dragon_skin_10
label: 1                          # stiffness rank, 1 = softest
stiffness_N_m_per_rad: 0.0064        # published
stiffness_source: published
damping_N_m_s_per_rad: 1.24e-05      # estimated: b = 2 zeta sqrt(k I), zeta = 0.1, I = m l^2/3 = 6e-7 kg m^2
damping_source: estimated
provenance:
  source: estimated               # the least certain value (damping)
  values:
    label: derived              # rank of the published stiffnesses
  note: "Dragon Skin 10; k from the paper's cantilever tests, b estimated (zeta = 0.1, 2 g / 30 mm specimen)"
