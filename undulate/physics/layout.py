"""Layout of the packed parameter vector ``p`` that every kernel takes.

One float64 vector keeps one compiled signature for every parameter set (no recompilation
across sweep points). ``p[:HEADER]`` holds scalars and the offsets of the variable-length blocks:

======  ===============================================================
index   content
======  ===============================================================
0       N, number of links
1       actuation mode: 0 = absolute (theta_N = phi), 1 = relative (theta_N - theta_{N-1} = phi)
2       g [m/s^2]
3       eps, sign regularisation [(m/s)^2]
4..8    offsets of the link lengths l [m], masses m [kg], inertias J [kg m^2] (N each),
        joint stiffness k [N m/rad], damping b [N m s/rad] (N-2 each)
9       offset of the actuation block
10, 11  offsets of the normal and tangential friction-law blocks
======  ===============================================================

Actuation block: ``A [rad], omega [rad/s], wave code, beta, s0, scale, n_seg,
breaks (n_seg + 1), coefficients (4 n_seg, scipy CubicSpline order c[k, i] row-major)``.
Wave codes: 0 trapezoid, 1 sine, 2 table (periodic cubic spline of the mean-removed samples,
evaluated at ``s + s0`` and divided by ``scale``).

Friction block: ``law code, a, b, c, n_tab, x (n_tab), y (n_tab), d (n_tab)``.
Law codes: 0 constant (a = mu0), 1 linear (a = mu0, b = slope [s/m]),
2 exp_plateau (a = mu0, b = mu_inf, c = v_c [m/s]), 3 table (PCHIP knots x [m/s], values y,
derivatives d, held constant outside).
"""

HEADER = 12
I_N, I_MODE, I_G, I_EPS = 0, 1, 2, 3
I_LEN, I_MASS, I_INERTIA, I_STIFF, I_DAMP, I_ACT, I_FRIC_N, I_FRIC_T = 4, 5, 6, 7, 8, 9, 10, 11

MODE_ABSOLUTE, MODE_RELATIVE = 0.0, 1.0
WAVE_TRAPEZOID, WAVE_SINE, WAVE_TABLE = 0.0, 1.0, 2.0
LAW_CONSTANT, LAW_LINEAR, LAW_EXP_PLATEAU, LAW_TABLE = 0.0, 1.0, 2.0, 3.0
