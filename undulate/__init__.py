"""undulate: mechanics of passive undulatory locomotion on land.

A planar chain of rigid links joined by viscoelastic joints, driven at the head by a servo and
moving on a substrate with anisotropic, speed-dependent dry friction (Yaqoob et al. 2023,
J. R. Soc. Interface 20: 20230330). See ``README.md`` for the commands.
"""

__version__ = "0.1.0"
