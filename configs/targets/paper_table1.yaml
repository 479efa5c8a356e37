# The physical robot's measured speeds (Yaqoob et al. 2023, J. R. Soc. Interface 20: 20230330,
# table 1): at the simulated optimum and at the experimental optimum of each substrate, with the
# printed standard deviations, and the printed gains over the best uniform body as ratios.
# The best uniform bodies are the experimental ones of figure 8's text (labels 4, 3, 3, 4 on
# cardboard, cloth, panel and POMC). The ratios carry no printed uncertainty: sigma 0.05 is
# ours. Not used by `make calibrate` (the model is fitted to the paper's simulations, figure 10);
# shipped so that users can fit the robot itself: undulate calibrate --targets <this file> --fit ...
description: "Measured speeds of the physical robot (table 1)"
source: "Yaqoob et al. 2023, J. R. Soc. Interface 20: 20230330, table 1 and figure 8"
observations:
  - {kind: speed, substrate: cardboard, joints: [3, 5, 4], value_mm_s: 31.93, sigma_mm_s: 0.34,
     label: "cardboard at the simulated optimum", source: "table 1"}
  - {kind: speed, substrate: cardboard, joints: [3, 4, 2], value_mm_s: 32.38, sigma_mm_s: 0.21,
     label: "cardboard experimental optimum", source: "table 1"}
  - {kind: ratio, substrate: cardboard, numerator: [3, 5, 4], denominator: [4, 4, 4],
     value: 1.69, sigma: 0.05, label: "cardboard gain at the simulated optimum",
     source: "table 1 (69 % over the best uniform body of figure 8)"}
  - {kind: speed, substrate: cloth, joints: [5, 5, 3], value_mm_s: 33.3, sigma_mm_s: 0.5,
     label: "cloth at the simulated optimum", source: "table 1"}
  - {kind: ratio, substrate: cloth, numerator: [5, 5, 3], denominator: [3, 3, 3],
     value: 2.84, sigma: 0.05, label: "cloth gain at the simulated optimum",
     source: "table 1 (184 % over the best uniform body of figure 8)"}
  - {kind: speed, substrate: panel, joints: [3, 5, 4], value_mm_s: 34.3, sigma_mm_s: 1.88,
     label: "panel at the simulated optimum", source: "table 1"}
  - {kind: speed, substrate: panel, joints: [4, 5, 2], value_mm_s: 44.5, sigma_mm_s: 0.15,
     label: "panel experimental optimum", source: "table 1"}
  - {kind: ratio, substrate: panel, numerator: [3, 5, 4], denominator: [3, 3, 3],
     value: 1.02, sigma: 0.05, label: "panel gain at the simulated optimum",
     source: "table 1 (2 % over the best uniform body of figure 8)"}
  - {kind: speed, substrate: pomc, joints: [4, 5, 3], value_mm_s: 38.4, sigma_mm_s: 4.6,
     label: "pomc at the simulated optimum", source: "table 1"}
  - {kind: speed, substrate: pomc, joints: [3, 5, 4], value_mm_s: 49.65, sigma_mm_s: 0.21,
     label: "pomc experimental optimum", source: "table 1"}
  - {kind: ratio, substrate: pomc, numerator: [4, 5, 3], denominator: [4, 4, 4],
     value: 1.17, sigma: 0.05, label: "pomc gain at the simulated optimum",
     source: "table 1 (17 % over the best uniform body of figure 8)"}
