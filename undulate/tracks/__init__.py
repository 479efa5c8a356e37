"""Experiments as data: tracked marker paths in, the metrics of a simulated run out.

- ``schema``: the track-import YAML (marker-to-link assignment, scale, frame rate);
- ``readers``: the plain CSV, Kinovea and DeepLabCut exports, read into one raw form with their
  size bounded before anything is parsed;
- ``trial``: cleaning (likelihood, dropped frames, scale, camera tilt) and the trial folder;
- ``metrics``: a trial and a simulated run measured by the same code (``undulate.metrics``),
  each metric with its period-to-period standard error, and trial sets combined;
- ``compare``: a trial against a run, metric by metric;
- ``synthetic``: marker exports made from a simulation (the shipped example data).
"""
