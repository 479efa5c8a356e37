"""A readable reference right-hand side: Newton-Euler with the joint forces as unknowns.

Independent of the fast kernel (different derivation, plain numpy, no packed parameter vector).
For every link ``i`` (zero-based, tail first), with ``f_j`` the force link ``j`` exerts on link
``j + 1`` through joint ``j`` (``f_{-1} = f_{N-1} = 0``, the ends are free):

    m_i a_i = F_i + f_{i-1} - f_i
    J_i ddtheta_i = (p_{i-1} - c_i) x f_{i-1} - (p_i - c_i) x f_i + C_i + torques_i

(``F_i`` and ``C_i`` the friction force and couple, ``torques_i`` the joints') and the joints
hold together: the acceleration of joint point ``p_j`` computed from link ``j`` equals the one
computed from link ``j + 1``. The servo adds one unknown couple ``tau`` and one
equation (the prescribed head angle, or the prescribed joint angle). All unknowns (centre
accelerations, angular accelerations, joint forces, tau) come from one dense linear solve.

Friction (docs/model.md §5, §5.1) acts at contact points, by default one at each link's centre.
A contact of link ``i`` sits at ``r = a t_i + b n_i`` from the centre (``a`` along, ``b``
across, in the world frame here). In the link's own rigid-body coordinates ``x_i = (c_i,
theta_i)`` its position is ``c_i + r(theta_i)``, so its velocity is ``J_i dx_i/dt`` with the
Jacobian ``J_i = [I_2, dr/dtheta_i]`` and the generalised force of a force ``F`` there is
``J_i^T F``: its first two entries are the force on the centre, the last the couple. The friction
law is applied to the contact velocity's components along the link's ``t_i`` and ``n_i`` with the
contact's share of the weight.

Servo models (docs/model.md §3.1), with their own states after the ``2 (N + 1)`` free ones:

- ``ideal``: the servo angle is the command ``phi_cmd(t)``;
- ``rate_limited``: state ``phi``; ``phi' = r tanh((phi_cmd - phi) / (T r))`` and ``phi''`` its
  derivative along the motion, written here as ``(phi_cmd' - phi') / (T cosh^2(.))``;
- ``motor``: states ``phi, phi'``; no constraint, ``tau`` is the couple the links feel, and the
  last equation is the rotor's, ``tau + J_r phi'' = tau_motor`` with ``tau_motor`` the PD demand
  clipped to the envelope ``stall (1 - |phi'| / no_load)^+``; the couple reported is
  ``tau_motor``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator


@dataclass
class Law:
    kind: str  # constant | linear | exp_plateau | table
    values: tuple

    def mu(self, v: float) -> float:
        if self.kind == "constant":
            return self.values[0]
        if self.kind == "linear":
            return max(self.values[0] + self.values[1] * v, 0.0)
        if self.kind == "exp_plateau":
            mu0, mu_inf, vc = self.values
            return mu_inf - (mu_inf - mu0) * np.exp(-v / vc)
        x, y = self.values
        return float(PchipInterpolator(x, y)(np.clip(v, x[0], x[-1])))


@dataclass
class Model:
    lengths: np.ndarray
    masses: np.ndarray
    inertias: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    amplitude: float
    omega: float
    wave: str  # trapezoid | sine | table
    beta: float
    relative: bool
    normal: Law
    tangential: Law
    eps: float
    g: float
    wave_table: tuple | None = None  # (phase, angle) samples for wave == "table"
    servo: str = "ideal"  # ideal | rate_limited | motor
    time_constant: float = 0.0
    max_rate: float = 0.0
    kp: float = 0.0
    kd: float = 0.0
    stall: float = 0.0
    no_load: float = 0.0
    rotor: float = 0.0
    # per link (tail first), the contacts (along [m], across [m], share); None: one at each centre
    contacts: list[list[tuple[float, float, float]]] | None = None

    def link_contacts(self) -> list[list[tuple[float, float, float]]]:
        if self.contacts is None:
            return [[(0.0, 0.0, 1.0)] for _ in self.lengths]
        return self.contacts

    def n_servo_states(self) -> int:
        return {"ideal": 0, "rate_limited": 1, "motor": 2}[self.servo]

    def servo_angle(self, t: float, y: np.ndarray) -> tuple[float, float, float | None]:
        """phi, phi' and (but for the motor, where it is an unknown) phi''."""
        base = 2 * (len(self.lengths) + 1)
        if self.servo == "ideal":
            return self.phi(t)
        if self.servo == "rate_limited":
            phi = y[base]
            cmd, dcmd, _ = self.phi(t)
            x = (cmd - phi) / (self.time_constant * self.max_rate)
            dphi = self.max_rate * np.tanh(x)
            return phi, dphi, (dcmd - dphi) / (self.time_constant * np.cosh(x) ** 2)
        return y[base], y[base + 1], None

    def motor_torque(self, t: float, phi: float, dphi: float) -> tuple[float, float, float]:
        """The torque, the PD demand and the envelope's bound."""
        cmd, dcmd, _ = self.phi(t)
        demand = self.kp * (cmd - phi) + self.kd * (dcmd - dphi)
        bound = self.stall * max(0.0, 1.0 - abs(dphi) / self.no_load)
        return float(np.clip(demand, -bound, bound)), demand, bound

    def waveform(self, s: float) -> tuple[float, float, float]:
        """w, w', w'' by direct formulas (trapezoid, sine) or scipy's periodic spline."""
        if self.wave == "sine":
            return np.sin(s), np.cos(s), -np.sin(s)
        if self.wave in ("trapezoid", "square"):  # the same formula (square: large beta)
            b = self.beta
            # w = tanh(b sin s)/tanh b; differentiate via sech^2 = 1 - tanh^2
            u = b * np.sin(s)
            w = np.tanh(u) / np.tanh(b)
            du = b * np.cos(s)
            ddu = -b * np.sin(s)
            sech2 = 1 / np.cosh(u) ** 2
            dw = sech2 * du / np.tanh(b)
            ddw = (sech2 * ddu - 2 * sech2 * np.tanh(u) * du**2) / np.tanh(b)
            return w, dw, ddw
        phase, angle = self.wave_table
        x = np.append(phase, phase[0] + 2 * np.pi)
        y = np.append(angle, angle[0])
        spl = CubicSpline(x, y, bc_type="periodic")
        fine = np.linspace(x[0], x[-1], 200001)
        mean = spl.integrate(x[0], x[-1]) / (2 * np.pi)
        vals = spl(fine) - mean
        # rising zero crossing and scale by brute force on a fine grid, then refine the root
        idx = np.nonzero((vals[:-1] < 0) & (vals[1:] >= 0))[0][0]
        from scipy.optimize import brentq

        s0 = brentq(lambda z: spl(z) - mean, fine[idx], fine[idx + 1], xtol=1e-15)
        scale = np.max(np.abs(vals))
        z = x[0] + (s + s0 - x[0]) % (2 * np.pi)
        return (spl(z) - mean) / scale, spl(z, 1) / scale, spl(z, 2) / scale

    def phi(self, t: float) -> tuple[float, float, float]:
        w, dw, ddw = self.waveform(self.omega * t)
        return (
            self.amplitude * w,
            self.amplitude * self.omega * dw,
            self.amplitude * self.omega**2 * ddw,
        )


def cross(a: np.ndarray, b: np.ndarray) -> float:
    return a[0] * b[1] - a[1] * b[0]


def _regularised_sign(f: float, eps: float) -> float:
    """Smooth sign of a speed: f / sqrt(f^2 + eps)."""
    return f / np.sqrt(f * f + eps)


def contact_jacobian(theta: float, a: float, b: float) -> np.ndarray:
    """``J = d(c + r)/d(c_x, c_y, theta)`` (2 x 3) of a contact at ``r = a t + b n``."""
    t = np.array([np.cos(theta), np.sin(theta)])
    n = np.array([-np.sin(theta), np.cos(theta)])
    dr = a * n - b * t  # d r / d theta
    return np.column_stack([np.eye(2), dr])


def contact_loads(
    model: Model, th: np.ndarray, dth: np.ndarray, centre_vel: list[np.ndarray]
) -> tuple[list[np.ndarray], float]:
    """Per link, the friction load ``(F_x, F_y, couple about the centre)`` as the sum of
    ``J^T F`` over its contacts, and the power the friction dissipates, ``-sum F . v``."""
    loads = []
    dissipated = 0.0
    for i, layout in enumerate(model.link_contacts()):
        tang = np.array([np.cos(th[i]), np.sin(th[i])])
        norm = np.array([-np.sin(th[i]), np.cos(th[i])])
        load = np.zeros(3)
        for a, b, share in layout:
            J = contact_jacobian(th[i], a, b)
            v = J @ np.array([*centre_vel[i], dth[i]])
            vt, vn = v @ tang, v @ norm
            F = (
                -model.g
                * share
                * model.masses[i]
                * (
                    model.tangential.mu(abs(vt)) * _regularised_sign(vt, model.eps) * tang
                    + model.normal.mu(abs(vn)) * _regularised_sign(vn, model.eps) * norm
                )
            )
            load += J.T @ F
            dissipated -= F @ v
        loads.append(load)
    return loads, dissipated


def newton_euler(model: Model, t: float, y: np.ndarray) -> tuple[np.ndarray, float]:
    """Full accelerations ``(ddu1, ddu2, ddtheta_1..N)`` and the servo couple ``tau``."""
    N = len(model.lengths)
    nf = N + 1
    u, du = y[:2], y[nf : nf + 2]
    th = np.empty(N)
    dth = np.empty(N)
    th[: N - 1] = y[2:nf]
    dth[: N - 1] = y[nf + 2 : 2 * nf]
    phi, dphi, ddphi = model.servo_angle(t, y)
    if model.relative:
        th[N - 1] = th[N - 2] + phi
        dth[N - 1] = dth[N - 2] + dphi
    else:
        th[N - 1] = phi
        dth[N - 1] = dphi
    tang = np.stack([np.cos(th), np.sin(th)], axis=1)
    norm = np.stack([-np.sin(th), np.cos(th)], axis=1)

    # positions and velocities by walking the chain
    joint = [np.array(u, dtype=float)]
    joint_vel = [np.array(du, dtype=float)]
    centre, centre_vel = [], []
    for i in range(N):
        centre.append(joint[-1] + 0.5 * model.lengths[i] * tang[i])
        centre_vel.append(joint_vel[-1] + 0.5 * model.lengths[i] * dth[i] * norm[i])
        joint.append(joint[-1] + model.lengths[i] * tang[i])
        joint_vel.append(joint_vel[-1] + model.lengths[i] * dth[i] * norm[i])

    # friction at the contacts: a force on each centre and a couple
    loads, _ = contact_loads(model, th, dth, centre_vel)
    friction = [load[:2] for load in loads]

    # joint torques on each link (spring-dampers on passive joints 0..N-3), friction couples
    torques = np.array([load[2] for load in loads])
    for j in range(N - 2):
        tq = -model.stiffness[j] * (th[j + 1] - th[j]) - model.damping[j] * (dth[j + 1] - dth[j])
        torques[j + 1] += tq
        torques[j] -= tq

    # unknowns: a_c (2N), ddth (N), joint forces f_j (2(N-1)), tau (1)
    n_unk = 2 * N + N + 2 * (N - 1) + 1

    def ia(i):  # column of link i's centre acceleration (x; y is the next one)
        return 2 * i

    def ith(i):  # column of link i's angular acceleration
        return 2 * N + i

    def jf(j):  # column of joint j's force (x; y is the next one)
        return 3 * N + 2 * j

    itau = n_unk - 1
    A = np.zeros((n_unk, n_unk))
    b = np.zeros(n_unk)
    row = 0
    for i in range(N):
        # m a = F + f_{i-1} - f_i
        for d in range(2):
            A[row, ia(i) + d] = model.masses[i]
            if i > 0:
                A[row, jf(i - 1) + d] = -1.0
            if i < N - 1:
                A[row, jf(i) + d] = 1.0
            b[row] = friction[i][d]
            row += 1
        # J ddth = r_back x f_{i-1} - r_front x f_i + torque (+ servo couple)
        r_back = joint[i] - centre[i]
        r_front = joint[i + 1] - centre[i]
        A[row, ith(i)] = model.inertias[i]
        if i > 0:  # - r_back x f_{i-1}
            A[row, jf(i - 1)] = -r_back[0] * 0 + r_back[1]
            A[row, jf(i - 1) + 1] = -r_back[0]
        if i < N - 1:  # + r_front x f_i
            A[row, jf(i)] = -r_front[1]
            A[row, jf(i) + 1] = r_front[0]
        if i == N - 1:
            A[row, itau] = -1.0
        if i == N - 2 and model.relative:
            A[row, itau] = 1.0
        b[row] = torques[i]
        row += 1
    for j in range(N - 1):
        # a_c(j) + l_j/2 (ddth_j n_j - dth_j^2 t_j)
        #     = a_c(j+1) - l_{j+1}/2 (ddth_{j+1} n_{j+1} - dth_{j+1}^2 t_{j+1})
        lj, lk = model.lengths[j], model.lengths[j + 1]
        for d in range(2):
            A[row, ia(j) + d] = 1.0
            A[row, ith(j)] = 0.5 * lj * norm[j][d]
            A[row, ia(j + 1) + d] = -1.0
            A[row, ith(j + 1)] = 0.5 * lk * norm[j + 1][d]
            b[row] = (
                0.5 * lj * dth[j] ** 2 * tang[j][d] + 0.5 * lk * dth[j + 1] ** 2 * tang[j + 1][d]
            )
            row += 1
    if model.servo == "motor":
        # the rotor: tau (on the links) + J_r phi'' = motor torque, phi'' from the link rates
        A[row, itau] = 1.0
        A[row, ith(N - 1)] = model.rotor
        if model.relative:
            A[row, ith(N - 2)] = -model.rotor
        b[row] = model.motor_torque(t, phi, dphi)[0]
    else:
        # servo constraint
        A[row, ith(N - 1)] = 1.0
        if model.relative:
            A[row, ith(N - 2)] = -1.0
        b[row] = ddphi
    row += 1
    assert row == n_unk
    x = np.linalg.solve(A, b)
    if model.servo == "motor":
        x[itau] = model.motor_torque(t, phi, dphi)[0]  # the couple reported: the motor's
    ddth = x[2 * N : 3 * N]
    # tail tip acceleration from link 0's centre
    a0 = x[0:2]
    ddu = a0 - 0.5 * model.lengths[0] * (ddth[0] * norm[0] - dth[0] ** 2 * tang[0])
    return np.concatenate([ddu, ddth]), float(x[itau])


def reference_rhs(model: Model, t: float, y: np.ndarray) -> np.ndarray:
    """dy/dt: free rates, free accelerations, then the servo states' derivatives."""
    nf = len(model.lengths) + 1
    ddq, _ = newton_euler(model, t, y)
    servo: list[float] = []
    if model.servo != "ideal":
        _, dphi, ddphi = model.servo_angle(t, y)
        servo = [dphi]
        if model.servo == "motor":
            ddphi = ddq[-1] - ddq[-2] if model.relative else ddq[-1]
            servo.append(ddphi)
    return np.concatenate([y[nf : 2 * nf], ddq[:nf], servo])


def energy_and_momenta(model: Model, t: float, y: np.ndarray) -> tuple[float, np.ndarray, float]:
    """Mechanical energy (kinetic, with the motor's rotor, + spring), linear momentum, angular
    momentum about the origin."""
    N = len(model.lengths)
    nf = N + 1
    th = np.empty(N)
    dth = np.empty(N)
    th[: N - 1] = y[2:nf]
    dth[: N - 1] = y[nf + 2 : 2 * nf]
    phi, dphi, _ = model.servo_angle(t, y)
    th[N - 1] = th[N - 2] + phi if model.relative else phi
    dth[N - 1] = dth[N - 2] + dphi if model.relative else dphi
    pos = np.array(y[:2], dtype=float)
    vel = np.array(y[nf : nf + 2], dtype=float)
    T = V = H = 0.0
    P = np.zeros(2)
    for i in range(N):
        t_i = np.array([np.cos(th[i]), np.sin(th[i])])
        n_i = np.array([-np.sin(th[i]), np.cos(th[i])])
        c = pos + 0.5 * model.lengths[i] * t_i
        v = vel + 0.5 * model.lengths[i] * dth[i] * n_i
        T += 0.5 * model.masses[i] * v @ v + 0.5 * model.inertias[i] * dth[i] ** 2
        P += model.masses[i] * v
        H += model.masses[i] * cross(c, v) + model.inertias[i] * dth[i]
        pos = pos + model.lengths[i] * t_i
        vel = vel + model.lengths[i] * dth[i] * n_i
    for j in range(N - 2):
        V += 0.5 * model.stiffness[j] * (th[j + 1] - th[j]) ** 2
    if model.servo == "motor":
        T += 0.5 * model.rotor * dphi**2
    return T + V, P, H


def power_terms(model: Model, t: float, y: np.ndarray) -> tuple[float, float, float]:
    """Servo power ``tau phi'`` [W], friction dissipation ``-sum F_i . v_i`` and joint-damping
    dissipation ``sum b_j (bend rate)^2`` [W] at ``(t, y)``."""
    N = len(model.lengths)
    nf = N + 1
    _, tau = newton_euler(model, t, y)
    phi, dphi, _ = model.servo_angle(t, y)
    th = np.empty(N)
    dth = np.empty(N)
    th[: N - 1] = y[2:nf]
    dth[: N - 1] = y[nf + 2 : 2 * nf]
    th[N - 1] = th[N - 2] + phi if model.relative else phi
    dth[N - 1] = dth[N - 2] + dphi if model.relative else dphi
    vel = np.array(y[nf : nf + 2], dtype=float)
    centre_vel = []
    for i in range(N):
        n_i = np.array([-np.sin(th[i]), np.cos(th[i])])
        centre_vel.append(vel + 0.5 * model.lengths[i] * dth[i] * n_i)
        vel = vel + model.lengths[i] * dth[i] * n_i
    _, friction = contact_loads(model, th, dth, centre_vel)
    damping = sum(model.damping[j] * (dth[j + 1] - dth[j]) ** 2 for j in range(N - 2))
    return tau * dphi, friction, float(damping)


def model_from_experiment(exp) -> Model:
    """The reference model of a validated ``undulate.config.Experiment`` (read by attribute only,
    so this module imports nothing from the package)."""

    def law(spec) -> Law:
        if spec.law == "constant":
            return Law("constant", (spec.mu0,))
        if spec.law == "linear":
            return Law("linear", (spec.mu0, spec.slope_s_per_m))
        if spec.law == "exp_plateau":
            return Law("exp_plateau", (spec.mu0, spec.mu_inf, spec.v_c_m_s))
        return Law("table", (np.array(spec.speed_m_s), np.array(spec.mu)))

    wave = exp.actuation.waveform
    servo = exp.actuation.servo
    body = exp.body
    layouts = body.link_contacts or ([body.contacts] * body.n_links if body.contacts else None)
    return Model(
        lengths=np.array(exp.body.lengths_m()),
        masses=np.array(exp.body.masses_kg()),
        inertias=np.array(exp.body.inertias_kg_m2()),
        stiffness=np.array([m.stiffness_N_m_per_rad for m in exp.joints]),
        damping=np.array([m.damping_N_m_s_per_rad for m in exp.joints]),
        amplitude=exp.actuation.amplitude_rad,
        omega=exp.actuation.omega_rad_s,
        wave=wave.shape,
        beta=getattr(wave, "beta", 0.0),
        relative=exp.actuation.mode == "relative",
        normal=law(exp.substrate.normal),
        tangential=law(exp.substrate.tangential),
        eps=exp.substrate.eps_m2_s2,
        g=exp.gravity_m_s2,
        wave_table=(np.array(wave.phase_rad), np.array(wave.angle_rad))
        if wave.shape == "table"
        else None,
        servo=servo.model,
        time_constant=getattr(servo, "time_constant_s", 0.0),
        max_rate=getattr(servo, "max_rate_rad_s", 0.0),
        kp=getattr(servo, "kp_N_m_per_rad", 0.0),
        kd=getattr(servo, "kd_N_m_s_per_rad", 0.0),
        stall=getattr(servo, "stall_torque_N_m", 0.0),
        no_load=getattr(servo, "no_load_rate_rad_s", 0.0),
        rotor=getattr(servo, "rotor_inertia_kg_m2", 0.0),
        contacts=None
        if layouts is None
        else [[(c.along_m, c.across_m, c.share) for c in layout] for layout in layouts],
    )
