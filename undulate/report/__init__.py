"""The paper reproduced: its studies (`undulate reproduce`), its claims against ours and the
self-contained report (`undulate report`).

- :mod:`~undulate.report.spec`: the study manifest and the claims file (validated configs)
- :mod:`~undulate.report.reproduce`: run every study, sharing points between them
- :mod:`~undulate.report.claims`: each claim evaluated on the study tables; the regression check
- :mod:`~undulate.report.claim_tests`: the test of each kind of claim (our value, and whether
  the claim holds)
- :mod:`~undulate.report.build`: figures, ``claims.json``/``.parquet``, ``report.md``,
  ``index.html`` (Jinja2, every figure embedded) and the README block, over
  :mod:`~undulate.report.figures` (the figures copied and drawn) and
  :mod:`~undulate.report.markdown` (``report.md``, the claims tables, the README block)
"""
