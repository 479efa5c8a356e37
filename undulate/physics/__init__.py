"""Pure numerical core: numpy/numba functions of float64 arrays and scalars only.

Nothing here imports config, I/O or plotting. Parameters reach the kernels as one packed
float64 vector whose layout is defined in :mod:`undulate.physics.layout`.
"""
