# Joint material 'PDMS (Sylgard 184)': stiffness from the paper's cantilever tests; damping is not published and
# is estimated as b = 2 zeta sqrt(k I) with zeta = 0.1 and a 2 g, 30 mm specimen.
name: pdms
label: 3                          # stiffness rank, 1 = softest
stiffness_N_m_per_rad: 0.02        # published
stiffness_source: published
damping_N_m_s_per_rad: 2.19e-05      # estimated: b = 2 zeta sqrt(k I), zeta = 0.1, I = m l^2/3 = 6e-7 kg m^2
damping_source: estimated
provenance:
  source: estimated               # the least certain value (damping)
  values:
    label: derived              # rank of the published stiffnesses
  note: "PDMS (Sylgard 184); k from the paper's cantilever tests, b estimated (zeta = 0.1, 2 g / 30 mm specimen)"
