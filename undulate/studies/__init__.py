"""Design studies beyond the material grid, over the point store of :mod:`undulate.sweeps`:

- :mod:`~undulate.studies.design`: grid axes (``--grid``), design variables (``--vary``) and
  how a set of values becomes a validated experiment;
- :mod:`~undulate.studies.optimize`: CMA-ES (one objective) and NSGA-II (speed and cost of
  transport), one batch per generation, checkpointed after each: the driver, over
  :mod:`~undulate.studies.optimizers` (the CMA-ES and NSGA-II adapters, the checkpoint),
  :mod:`~undulate.studies.trials` (feasibility, the trials table, the Pareto front) and
  :mod:`~undulate.studies.optima` (re-simulation, snapping to materials, the figures);
- :mod:`~undulate.studies.sensitivity`: Morris screening and Sobol indices (SALib).

The grid sweep over any config fields (``undulate sweep``) is a sweep kind
(:mod:`undulate.sweeps.kinds.fields`); it uses :mod:`~undulate.studies.design` for its axes.
"""
