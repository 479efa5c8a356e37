# Every published number and qualitative claim of Yaqoob et al. 2023 that `undulate report`
# compares with ours, with its place in the paper (figure, table, section). `test` names how
# ours is computed and compared (undulate/report/claims.py documents each test and what its
# `tolerance` means); `basis` says what kind of agreement it is: an independent prediction of a
# published number or body (prediction, the default), a number fitted to (fitted) or chosen to
# fall in the range of (range-fitted) the paper's, or a qualitative statement (qualitative: an
# ordering, a sign, a dependence). `strength: weak` marks a tolerance that a clearly different
# answer would pass too; left out, it follows from the tolerance (claims.py, claim_strength).
paper: "Yaqoob et al. 2023, J. R. Soc. Interface 20: 20230330"
claims:
  - id: fig08.best-uniform.cardboard
    study: fig08
    source: "figure 8 and its text; figure 10 caption"
    statement: "the fastest uniform body on cardboard is (4,4,4)"
    test: best_uniform
    paper: "(4,4,4)"
    substrate: cardboard
    accepted: [4]
    note: "paper: Elastic 50A (label 4), the best uniform stiffness on cardboard both experimentally and in the paper's simulations; the paper's value is measured on the robot, ours simulated"
  - id: fig08.best-uniform.cloth
    study: fig08
    source: "figure 8 and its text; figure 10 caption"
    statement: "the fastest uniform body on cloth is (3,3,3)"
    test: best_uniform
    paper: "(3,3,3)"
    substrate: cloth
    accepted: [3]
    note: "paper: PDMS (label 3), measured; the paper's value is measured on the robot, ours simulated"
  - id: fig08.best-uniform.panel
    study: fig08
    source: "figure 8 and its text; figure 10 caption"
    statement: "the fastest uniform body on panel is (3,3,3)"
    test: best_uniform
    paper: "(3,3,3)"
    substrate: panel
    accepted: [3]
    note: "paper: PDMS (label 3), measured; the paper's value is measured on the robot, ours simulated"
  - id: fig08.best-uniform.pomc
    study: fig08
    source: "figure 8 and its text; figure 10 caption"
    statement: "the fastest uniform body on POMC is (4,4,4) or (3,3,3)"
    test: best_uniform
    paper: "(4,4,4) or (3,3,3)"
    substrate: pomc
    accepted: [3, 4]
    note: "paper: Elastic 50A (label 4) in the text of figure 8, (3,3,3) in the caption of figure 10; either counts; the paper's value is measured on the robot, ours simulated"
  - id: fig10.optimum.cardboard
    study: fig10
    source: "figure 10 (caption)"
    statement: "the fastest of the 125 combinations on cardboard is (3,5,4)"
    test: optimum
    paper: "(3,5,4)"
    substrate: cardboard
    body: [3, 5, 4]
  - id: fig10.optimum.cloth
    study: fig10
    source: "figure 10 (caption)"
    statement: "the fastest of the 125 combinations on cloth is (5,5,3)"
    test: optimum
    paper: "(5,5,3)"
    substrate: cloth
    body: [5, 5, 3]
  - id: fig10.optimum.panel
    study: fig10
    source: "figure 10 (caption)"
    statement: "the fastest of the 125 combinations on panel is (3,5,4)"
    test: optimum
    paper: "(3,5,4)"
    substrate: panel
    body: [3, 5, 4]
  - id: fig10.optimum.pomc
    study: fig10
    source: "figure 10 (caption)"
    statement: "the fastest of the 125 combinations on POMC is (4,5,3)"
    test: optimum
    paper: "(4,5,3)"
    substrate: pomc
    body: [4, 5, 3]
  - id: fig10.speed.cardboard
    study: fig10
    source: "figure 10 (caption)"
    statement: "the simulated top speed of the grid on cardboard is 23.78 mm/s"
    test: speed
    paper: "23.78 mm/s"
    paper_value: 23.78
    substrate: cardboard
    tolerance: 0.25
    basis: range-fitted
    note: "our optimum's speed; the friction coefficients were chosen so that simulated speeds fall in the paper's 20-35 mm/s range"
  - id: fig10.speed.cloth
    study: fig10
    source: "figure 10 (caption)"
    statement: "the simulated top speed of the grid on cloth is 23.6 mm/s"
    test: speed
    paper: "23.6 mm/s"
    paper_value: 23.6
    substrate: cloth
    tolerance: 0.25
    basis: range-fitted
    note: "our optimum's speed; the friction coefficients were chosen so that simulated speeds fall in the paper's 20-35 mm/s range"
  - id: fig10.speed.panel
    study: fig10
    source: "figure 10 (caption)"
    statement: "the simulated top speed of the grid on panel is 28.20 mm/s"
    test: speed
    paper: "28.20 mm/s"
    paper_value: 28.20
    substrate: panel
    tolerance: 0.25
    basis: range-fitted
    note: "our optimum's speed; the friction coefficients were chosen so that simulated speeds fall in the paper's 20-35 mm/s range"
  - id: fig10.speed.pomc
    study: fig10
    source: "figure 10 (caption)"
    statement: "the simulated top speed of the grid on POMC is 33.74 mm/s"
    test: speed
    paper: "33.74 mm/s"
    paper_value: 33.74
    substrate: pomc
    tolerance: 0.25
    basis: range-fitted
    note: "our optimum's speed; the friction coefficients were chosen so that simulated speeds fall in the paper's 20-35 mm/s range"
  - id: fig10.law
    study: fig10
    source: "section 3 (figure 10): the law found over all substrates"
    statement: "the fastest combinations obey k1 <= k2 > k3 on every substrate"
    test: law_top
    basis: qualitative
    paper: "k1 <= k2 > k3"
    top: 5
    note: "holds when all of the 5 fastest combinations of every substrate obey the law (40 of the 125 do)"
  - id: fig12.frequency-vs-substrate
    study: fig12
    source: "figure 12 and its text"
    statement: "the optimum drive frequency of a body hardly depends on the substrate"
    test: frequency_spread
    basis: qualitative
    paper: "hardly depends on the substrate"
    tolerance: 1.32
    note: "each uniform body's fastest drive frequency (1-30 rad/s) on the four substrates spans at most the tolerance (2 grid steps, rad/s)"
  - id: fig12.frequency-vs-stiffness
    study: fig12
    source: "figure 12 and its text"
    statement: "the optimum drive frequency depends on the body's stiffness"
    test: frequency_range
    basis: qualitative
    paper: "depends on stiffness"
    tolerance: 1.32
    note: "the median over substrates of each uniform body's fastest drive frequency differs between bodies by more than the tolerance (2 grid steps, rad/s)"
  - id: fig12.peak-height-vs-substrate
    study: fig12
    source: "figure 12 and its text"
    statement: "the substrate sets the height of the peak"
    test: peak_height_spread
    basis: qualitative
    paper: "the substrate sets the height of the peak"
    tolerance: 0.1
    note: "every uniform body's top speed (1-30 rad/s) differs between its slowest and fastest substrate by more than the tolerance (relative)"
  - id: fig13.band.cardboard
    study: fig13
    source: "figure 13 and its text"
    statement: "(3,5,4) has a wider band of effective frequencies than (5,1,5) on cardboard"
    test: band_wider
    basis: qualitative
    paper: "(3,5,4) widens the band of effective frequencies"
    substrate: cardboard
    body: [3, 5, 4]
    against: [5, 1, 5]
    tolerance: 0.5
    note: "effective: a speed of at least the tolerance times the higher of the two bodies' top speeds on the substrate; band width in rad/s over the 1-50 rad/s grid"
  - id: fig13.band.panel
    study: fig13
    source: "figure 13 and its text"
    statement: "(3,5,4) has a wider band of effective frequencies than (5,1,5) on panel"
    test: band_wider
    basis: qualitative
    paper: "(3,5,4) widens the band of effective frequencies"
    substrate: panel
    body: [3, 5, 4]
    against: [5, 1, 5]
    tolerance: 0.5
    note: "effective: a speed of at least the tolerance times the higher of the two bodies' top speeds on the substrate; band width in rad/s over the 1-50 rad/s grid"
  - id: table1.simulated-optimum.speed.cardboard
    study: table1
    source: "table 1; section 4 (within a factor of 2)"
    statement: "our speed of the paper's simulated optimum (3,5,4) on cardboard is within a factor of 2 of the robot's 31.93 ± 0.34 mm/s"
    test: factor
    paper: "31.93 ± 0.34 mm/s"
    paper_value: 31.93
    substrate: cardboard
    body: [3, 5, 4]
    tolerance: 2.0
    note: "the paper: simulated and experimental speeds agree within a factor of 2"
  - id: table1.simulated-optimum.gain.cardboard
    study: table1
    source: "table 1"
    statement: "the paper's simulated optimum (3,5,4) on cardboard is faster than the best uniform body (robot: +69 %)"
    test: gain_positive
    basis: qualitative
    paper: "+69 %"
    paper_value: 69
    substrate: cardboard
    body: [3, 5, 4]
    note: "ours: 100 (speed / our best uniform speed - 1); holds when positive, as every published gain is"
  - id: table1.simulated-optimum.speed.cloth
    study: table1
    source: "table 1; section 4 (within a factor of 2)"
    statement: "our speed of the paper's simulated optimum (5,5,3) on cloth is within a factor of 2 of the robot's 33.3 ± 0.5 mm/s"
    test: factor
    paper: "33.3 ± 0.5 mm/s"
    paper_value: 33.3
    substrate: cloth
    body: [5, 5, 3]
    tolerance: 2.0
    note: "the paper: simulated and experimental speeds agree within a factor of 2"
  - id: table1.simulated-optimum.gain.cloth
    study: table1
    source: "table 1"
    statement: "the paper's simulated optimum (5,5,3) on cloth is faster than the best uniform body (robot: +184 %)"
    test: gain_positive
    basis: qualitative
    paper: "+184 %"
    paper_value: 184
    substrate: cloth
    body: [5, 5, 3]
    note: "ours: 100 (speed / our best uniform speed - 1); holds when positive, as every published gain is"
  - id: table1.simulated-optimum.speed.panel
    study: table1
    source: "table 1; section 4 (within a factor of 2)"
    statement: "our speed of the paper's simulated optimum (3,5,4) on panel is within a factor of 2 of the robot's 34.30 ± 1.88 mm/s"
    test: factor
    paper: "34.30 ± 1.88 mm/s"
    paper_value: 34.3
    substrate: panel
    body: [3, 5, 4]
    tolerance: 2.0
    note: "the paper: simulated and experimental speeds agree within a factor of 2"
  - id: table1.simulated-optimum.gain.panel
    study: table1
    source: "table 1"
    statement: "the paper's simulated optimum (3,5,4) on panel is faster than the best uniform body (robot: +2 %)"
    test: gain_positive
    basis: qualitative
    paper: "+2 %"
    paper_value: 2
    substrate: panel
    body: [3, 5, 4]
    note: "ours: 100 (speed / our best uniform speed - 1); holds when positive, as every published gain is"
  - id: table1.simulated-optimum.speed.pomc
    study: table1
    source: "table 1; section 4 (within a factor of 2)"
    statement: "our speed of the paper's simulated optimum (4,5,3) on POMC is within a factor of 2 of the robot's 38.4 ± 4.6 mm/s"
    test: factor
    paper: "38.4 ± 4.6 mm/s"
    paper_value: 38.4
    substrate: pomc
    body: [4, 5, 3]
    tolerance: 2.0
    note: "the paper: simulated and experimental speeds agree within a factor of 2"
  - id: table1.simulated-optimum.gain.pomc
    study: table1
    source: "table 1"
    statement: "the paper's simulated optimum (4,5,3) on POMC is faster than the best uniform body (robot: +17 %)"
    test: gain_positive
    basis: qualitative
    paper: "+17 %"
    paper_value: 17
    substrate: pomc
    body: [4, 5, 3]
    note: "ours: 100 (speed / our best uniform speed - 1); holds when positive, as every published gain is"
  - id: table1.experimental-optimum.speed.cardboard
    study: table1
    source: "table 1; section 4 (within a factor of 2)"
    statement: "our speed of the robot's optimum (3,4,2) on cardboard is within a factor of 2 of the robot's 32.38 ± 0.21 mm/s"
    test: factor
    paper: "32.38 ± 0.21 mm/s"
    paper_value: 32.38
    substrate: cardboard
    body: [3, 4, 2]
    tolerance: 2.0
    note: "the paper: simulated and experimental speeds agree within a factor of 2"
  - id: table1.experimental-optimum.gain.cardboard
    study: table1
    source: "table 1"
    statement: "the robot's optimum (3,4,2) on cardboard is faster than the best uniform body (robot: +71 %)"
    test: gain_positive
    basis: qualitative
    paper: "+71 %"
    paper_value: 71
    substrate: cardboard
    body: [3, 4, 2]
    note: "ours: 100 (speed / our best uniform speed - 1); holds when positive, as every published gain is"
  - id: table1.experimental-optimum.speed.cloth
    study: table1
    source: "table 1; section 4 (within a factor of 2)"
    statement: "our speed of the robot's optimum (5,5,3) on cloth is within a factor of 2 of the robot's 33.3 ± 0.5 mm/s"
    test: factor
    paper: "33.3 ± 0.5 mm/s"
    paper_value: 33.3
    substrate: cloth
    body: [5, 5, 3]
    tolerance: 2.0
    note: "the paper: simulated and experimental speeds agree within a factor of 2"
  - id: table1.experimental-optimum.gain.cloth
    study: table1
    source: "table 1"
    statement: "the robot's optimum (5,5,3) on cloth is faster than the best uniform body (robot: +184 %)"
    test: gain_positive
    basis: qualitative
    paper: "+184 %"
    paper_value: 184
    substrate: cloth
    body: [5, 5, 3]
    note: "ours: 100 (speed / our best uniform speed - 1); holds when positive, as every published gain is"
  - id: table1.experimental-optimum.speed.panel
    study: table1
    source: "table 1; section 4 (within a factor of 2)"
    statement: "our speed of the robot's optimum (4,5,2) on panel is within a factor of 2 of the robot's 44.5 ± 0.15 mm/s"
    test: factor
    paper: "44.5 ± 0.15 mm/s"
    paper_value: 44.5
    substrate: panel
    body: [4, 5, 2]
    tolerance: 2.0
    note: "the paper: simulated and experimental speeds agree within a factor of 2"
  - id: table1.experimental-optimum.gain.panel
    study: table1
    source: "table 1"
    statement: "the robot's optimum (4,5,2) on panel is faster than the best uniform body (robot: +31 %)"
    test: gain_positive
    basis: qualitative
    paper: "+31 %"
    paper_value: 31
    substrate: panel
    body: [4, 5, 2]
    note: "ours: 100 (speed / our best uniform speed - 1); holds when positive, as every published gain is"
  - id: table1.experimental-optimum.speed.pomc
    study: table1
    source: "table 1; section 4 (within a factor of 2)"
    statement: "our speed of the robot's optimum (3,5,4) on POMC is within a factor of 2 of the robot's 49.65 ± 0.21 mm/s"
    test: factor
    paper: "49.65 ± 0.21 mm/s"
    paper_value: 49.65
    substrate: pomc
    body: [3, 5, 4]
    tolerance: 2.0
    note: "the paper: simulated and experimental speeds agree within a factor of 2"
  - id: table1.experimental-optimum.gain.pomc
    study: table1
    source: "table 1"
    statement: "the robot's optimum (3,5,4) on POMC is faster than the best uniform body (robot: +51 %)"
    test: gain_positive
    basis: qualitative
    paper: "+51 %"
    paper_value: 51
    substrate: pomc
    body: [3, 5, 4]
    note: "ours: 100 (speed / our best uniform speed - 1); holds when positive, as every published gain is"
  - id: false-law.panel
    study: false_law
    source: "section 4 (the false law, after table 1)"
    statement: "all 40 panel combinations with k1 > k2 <= k3 are slower than (3,5,4)"
    test: false_law
    basis: qualitative
    paper: "all 40 slower than (3,5,4) (34.3 mm/s on the robot)"
    paper_value: 40
    substrate: panel
    against: [3, 5, 4]
    note: "ours: how many of the 40 are slower than our (3,5,4) on the panel"
