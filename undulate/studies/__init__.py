"""Design studies beyond the material grid, over the point store of :mod:`undulate.sweeps`:

- :mod:`~undulate.studies.design`: grid axes (``--grid``), design variables (``--vary``) and
  how a set of values becomes a validated experiment;
- :mod:`~undulate.studies.optimize`: CMA-ES (one objective) and NSGA-II (speed and cost of
  transport), one batch per generation, checkpointed after each;
- :mod:`~undulate.studies.sensitivity`: Morris screening and Sobol indices (SALib).

The grid sweep over any config fields (``undulate sweep``) is a sweep kind
(:mod:`undulate.sweeps.kinds.fields`); it uses :mod:`~undulate.studies.design` for its axes.
"""
