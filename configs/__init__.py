"""The shipped configs, installed as the package data of ``undulate.configs``.

This folder is the one place the shipped YAML files live and are edited; ``pyproject.toml`` maps
it to the package ``undulate.configs`` so that an installed undulate (editable or a wheel) finds
them through :mod:`importlib.resources`, from any working directory.
"""
