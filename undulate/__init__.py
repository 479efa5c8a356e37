"""undulate: mechanics of passive undulatory locomotion on land.

A planar chain of rigid links joined by viscoelastic joints, driven at the head by a servo and
moving on a substrate with anisotropic, speed-dependent dry friction (Yaqoob et al. 2023,
J. R. Soc. Interface 20: 20230330). See ``README.md`` for the commands and ``docs/api.md`` for
the Python API (:mod:`undulate.api`): ``undulate.simulate``, ``undulate.sweep_stiffness``,
``undulate.read_results``, ...
"""

__version__ = "0.1.0"

# the Python API, loaded on first use so that ``import undulate`` (and the CLI's --help) stays
# cheap: numpy, pandas and numba are imported only by the call that needs them
_API = (
    "Results",
    "Simulation",
    "calibrate",
    "load_experiment",
    "optimize",
    "read_results",
    "simulate",
    "sweep",
    "sweep_frequency",
    "sweep_stiffness",
)
__all__ = ["__version__", *_API]


def __getattr__(name: str) -> object:
    if name not in _API:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from undulate import api  # lazy: the API loads numpy, pandas and numba on first use

    value = getattr(api, name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_API})
