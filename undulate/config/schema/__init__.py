"""The pydantic models of every YAML file, one module per concept.

``base`` (the strict base model, provenance tags), ``friction`` (friction laws, substrates),
``material`` (joint materials), ``actuation`` (waveforms, the head drive), ``body`` (the chain
of links), ``run`` (protocol, solver, run cost, experiments) and ``sweeps`` (stiffness and
frequency sweeps). Import them from :mod:`undulate.config`, which names every public
object of the package.
"""
