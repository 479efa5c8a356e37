# The studies of Yaqoob et al. 2023 that `undulate reproduce` (make reproduce) runs, in this
# order, one per figure and table. Each sweep study is a shipped sweep config run by a sweep
# kind; points shared between studies (figure 8, table 1 and the false-law test are points of
# the figure 10 grid) are computed once. `undulate report` then compares the results with the
# published numbers and claims listed in claims.yaml.
paper: "Yaqoob et al. 2023, Towards the optimization of passive undulatory locomotion on land, J. R. Soc. Interface 20: 20230330"
claims: claims.yaml
expected: expected.json
studies:
  - id: fig08
    title: "Figure 8: uniform bodies"
    about: "The five uniform bodies (one material on every passive joint) on the four substrates at 15.7 rad/s."
    kind: sweep-frequency
    config: fig08.yaml
    figures: false            # one drive frequency: the report draws its own figure
  - id: fig10
    title: "Figure 10: the stiffness grid"
    about: "Every material on every passive joint (125 combinations) on each of the four substrates at 15.7 rad/s."
    kind: sweep-stiffness
    config: fig10.yaml
  - id: fig11
    title: "Figure 11: centreline of each substrate's optimum"
    about: "One run of each substrate's optimum of the figure 10 study: centreline snapshots over the last period in the centre-of-mass frame, and an animation of the whole run."
    kind: optima-runs
    config: fig11.yaml
    optima_of: fig10
  - id: fig12
    title: "Figure 12: drive frequency, uniform bodies"
    about: "The five uniform bodies from 1 to 30 rad/s (grid step 0.66 rad/s) on the four substrates."
    kind: sweep-frequency
    config: fig12.yaml
  - id: fig13
    title: "Figure 13: drive frequency, (3,5,4) against (5,1,5)"
    about: "The bodies (3,5,4) and (5,1,5) from 1 to 50 rad/s (grid step 0.66 rad/s) on cardboard and panel."
    kind: sweep-frequency
    config: fig13.yaml
  - id: table1
    title: "Table 1: the paper's optima, and their gains over the best uniform body"
    about: "Our speeds at the paper's simulated optima and at the optima found with the robot, against the robot's measured speeds, and each one's gain over our best uniform body."
    kind: sweep-frequency
    config: table1.yaml
    figures: false            # one drive frequency: the report draws its own figure
  - id: false_law
    title: "The false law k1 > k2 <= k3"
    about: "The 40 combinations with k1 > k2 <= k3 on the panel, each against (3,5,4)."
    kind: sweep-frequency
    config: false_law.yaml
    figures: false            # one drive frequency: the report draws its own figure
