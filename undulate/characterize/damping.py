"""Damping of a joint specimen from a free-decay trace (docs/model.md §4).

Peak-to-peak amplitudes ``a_i`` of successive oscillations, logarithmic decrement
``delta = (1/n) ln(a_1 / a_{n+1})``, damping ratio ``zeta = delta / sqrt(4 pi^2 + delta^2)``,
damping ``b = 2 zeta sqrt(k I)``, ``I = m l^2 / 3``. A pure function of arrays: no files, no
printing.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from undulate.characterize.numerics import numerical_failures, positive_option, r_squared
from undulate.errors import DataError


@dataclass(frozen=True)
class DampingFit:
    """Free-decay analysis (docs/model.md §4).

    ``peak_*``/``trough_*`` are the (sinusoid-refined) extrema of the cycles used, in the trace
    after removing ``offset``; ``amplitudes`` are the peak-to-peak amplitudes ``a_1 .. a_{n+1}``
    (each peak minus the trough after it). ``log_decrement`` is the two-point value over
    ``cycles`` oscillations; ``log_decrement_fit`` the slope of ``ln a_i`` against ``i`` (the
    robustness check). ``log_decrement_se`` propagates the amplitude scatter about the fitted
    exponential to the two end amplitudes; the other SEs follow from it.
    """

    signal_column: str
    offset: float
    cycles: int
    peak_times_s: np.ndarray
    peak_values: np.ndarray
    trough_times_s: np.ndarray
    trough_values: np.ndarray
    amplitudes: np.ndarray
    log_decrement: float
    log_decrement_se: float
    log_decrement_fit: float
    log_decrement_fit_se: float
    log_fit_intercept: float
    log_fit_r2: float
    damping_ratio: float
    damping_ratio_se: float
    stiffness_N_m_per_rad: float
    mass_kg: float
    length_m: float
    inertia_kg_m2: float
    damping_N_m_s_per_rad: float
    damping_se_N_m_s_per_rad: float
    damped_period_s: float
    damped_period_se_s: float
    damped_frequency_hz: float
    damped_omega_rad_s: float
    natural_omega_rad_s: float
    model_omega_rad_s: float
    notes: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """Every field, with the signal's unit (m or rad) in the names of signal-valued ones."""
        unit = "rad" if self.signal_column == "angle_rad" else "m"
        rename = {
            "offset": f"rest_offset_{unit}",
            "peak_values": f"peak_values_{unit}",
            "trough_values": f"trough_values_{unit}",
            "amplitudes": f"peak_to_peak_amplitudes_{unit}",
        }
        return {
            rename.get(k, k): (v.tolist() if isinstance(v, np.ndarray) else v)
            for k, v in asdict(self).items()
        }


def _refine_extremum(
    t: np.ndarray, y: np.ndarray, i: int, omega: float, sign: float
) -> tuple[float, float]:
    """Time and value of the extremum near sample ``i`` from a local least-squares sinusoid.

    ``y ~ c0 + c1 cos(omega s) + c2 sin(omega s)``, ``s = t - t_i``, over a quarter period each
    side: every sample of the half-cycle contributes, so the value is far less noisy (and less
    biased upwards by picking the largest noisy sample) than the sample itself. The decay within
    the window scales every cycle alike and so cancels in amplitude ratios.
    """
    quarter = 0.5 * math.pi / omega
    sel = np.abs(t - t[i]) <= quarter
    if sel.sum() < 5:
        return float(t[i]), float(y[i])
    s = t[sel] - t[i]
    design = np.column_stack([np.ones_like(s), np.cos(omega * s), np.sin(omega * s)])
    c0, c1, c2 = np.linalg.lstsq(design, y[sel], rcond=None)[0]
    radius = math.hypot(c1, c2)
    phase = math.atan2(c2, c1) if sign > 0 else math.atan2(-c2, -c1)
    shift = phase / omega
    if not abs(shift) <= quarter:
        return float(t[i]), float(y[i])
    return float(t[i] + shift), float(c0 + sign * radius)


def _cycles_from_extrema(
    t: np.ndarray, y: np.ndarray, peaks: np.ndarray, troughs: np.ndarray
) -> tuple[list[int], list[int]]:
    """The first run of regular oscillations: each peak with the trough after it.

    Stops at the first peak whose spacing from the previous one is off the median period by
    more than 30 % (noise peaks in the tail, a second release, the end of the trace).
    """
    if peaks.size < 2:
        return [], []
    period = float(np.median(np.diff(t[peaks])))
    pairs_p, pairs_t = [], []
    for j, p in enumerate(peaks):
        if j > 0 and not 0.7 * period < t[p] - t[peaks[j - 1]] < 1.3 * period:
            break
        nxt = peaks[j + 1] if j + 1 < peaks.size else y.size
        between = troughs[(troughs > p) & (troughs < nxt)]
        if between.size == 0:
            break
        tr = int(between[np.argmin(y[between])])
        if not 0.2 * period < t[tr] - t[p] < 0.8 * period:
            break
        pairs_p.append(int(p))
        pairs_t.append(tr)
    return pairs_p, pairs_t


@numerical_failures("damping fit")
def fit_damping(
    time_s: np.ndarray,
    signal: np.ndarray,
    *,
    stiffness_N_m_per_rad: float,
    mass_kg: float,
    length_m: float,
    cycles: int | None = None,
    signal_column: str = "displacement_m",
) -> DampingFit:
    """Damping of a joint specimen from a free-decay trace (docs/model.md §4).

    The rest offset (first the median of the last 20 % of the trace, then fitted to the
    extrema with the decay envelope) is removed; peaks and troughs are
    found with :func:`scipy.signal.find_peaks` at a prominence of
    ``max(2 % of the trace's range, 8 noise sigma)`` and refined by a local least-squares
    sinusoid over half a period.

    Parameters
    ----------
    time_s, signal : (n,) arrays
        Strictly increasing times and the tip displacement (m) or angle (rad).
    stiffness_N_m_per_rad, mass_kg, length_m : float
        ``k`` of the specimen, its mass ``m`` and length ``l`` (``I = m l^2 / 3``).
    cycles : int, optional
        ``n``, the oscillations between the two amplitudes of the decrement (default: all).
    """
    from scipy.signal import find_peaks  # lazy: scipy, slow to import

    k = positive_option("--stiffness", stiffness_N_m_per_rad)
    m = positive_option("--mass", mass_kg)
    length = positive_option("--length", length_m)
    t = np.asarray(time_s, dtype=np.float64)
    x = np.asarray(signal, dtype=np.float64)
    if t.shape != x.shape or t.ndim != 1:
        raise DataError("time and signal must be 1-D arrays of the same length")
    if t.size < 20:
        raise DataError(f"too few samples for a free-decay trace: {t.size}, need at least 20")
    if not np.all(np.diff(t) > 0):
        i = int(np.flatnonzero(~(np.diff(t) > 0))[0])
        raise DataError(f"time_s must be strictly increasing (row {i + 2} of the data is not)")
    tail = x[int(0.8 * x.size) :]
    offset = float(np.median(tail))
    y = x - offset
    p2p_range = float(y.max() - y.min())
    if not p2p_range > 0:
        raise DataError("the trace is constant: no oscillation to analyse")
    # noise from second differences (a smooth trace sampled finely has almost none), capped by
    # the scatter of the tail, which is noise once the oscillation has died out
    d2 = y[2:] - 2 * y[1:-1] + y[:-2]
    sigma_d2 = 1.4826 * float(np.median(np.abs(d2 - np.median(d2)))) / math.sqrt(6.0)
    sigma = min(sigma_d2, float(np.std(tail)))
    prominence = min(max(0.02 * p2p_range, 8.0 * sigma), 0.25 * p2p_range)
    peaks, _ = find_peaks(y, prominence=prominence)
    troughs, _ = find_peaks(-y, prominence=prominence)
    idx_p, idx_t = _cycles_from_extrema(t, y, peaks, troughs)
    if len(idx_p) < 3:
        raise DataError(
            f"too few oscillation peaks: found {len(idx_p)} regular cycle(s), need at least 3 "
            "(is the trace overdamped, too short, or not a free decay?)"
        )
    samples_per_period = (idx_p[-1] - idx_p[0]) / (len(idx_p) - 1)
    if samples_per_period < 6:
        raise DataError(
            f"only {samples_per_period:.1f} samples per oscillation; record at a higher frame "
            "rate (>= 6)"
        )
    omega_guess = 2 * math.pi * (len(idx_p) - 1) / float(t[idx_p[-1]] - t[idx_p[0]])
    pk = np.array([_refine_extremum(t, y, i, omega_guess, +1.0) for i in idx_p])
    tr = np.array([_refine_extremum(t, y, i, omega_guess, -1.0) for i in idx_t])
    amplitudes_all = pk[:, 1] - tr[:, 1]
    available = amplitudes_all.size - 1
    n = available if cycles is None else int(cycles)
    if n < 2:
        raise DataError(f"--cycles must be at least 2 (got {n})")
    if n > available:
        raise DataError(
            f"--cycles {n}: the trace has only {available} full cycles between detected peaks"
        )
    a = amplitudes_all[: n + 1]
    pk, tr = pk[: n + 1], tr[: n + 1]
    if not np.all(a > 0):
        raise DataError("non-positive peak-to-peak amplitude; the trace is not a clean oscillation")
    ratio = math.log(a[0] / a[-1])
    # robustness check: straight line through ln a_i against the cycle number
    i = np.arange(a.size, dtype=np.float64)
    design = np.column_stack([np.ones_like(i), i])
    (c0, c1), *_ = np.linalg.lstsq(design, np.log(a), rcond=None)
    resid_log = np.log(a) - (c0 + c1 * i)
    dof = a.size - 2
    s_log = math.sqrt(float(np.sum(resid_log**2)) / dof)
    sii = float(np.sum((i - i.mean()) ** 2))
    delta_fit, delta_fit_se = float(-c1), s_log / math.sqrt(sii)
    # amplitude noise about the fitted exponential, propagated to ln(a_1 / a_{n+1})
    sigma_a = math.sqrt(float(np.sum((a - np.exp(c0 + c1 * i)) ** 2)) / dof)
    ratio_se = math.hypot(sigma_a / a[0], sigma_a / a[-1])
    if not ratio > max(0.01, 2.0 * ratio_se) or not delta_fit > 0:
        raise DataError(
            f"the trace does not decay: peak-to-peak amplitude {a[0]:.3g} -> {a[-1]:.3g} over {n} "
            "cycles "
            f"(ln ratio {ratio:.3g} ± {ratio_se:.2g}); a free-decay test needs a decaying "
            "oscillation"
        )
    delta, delta_se = ratio / n, ratio_se / n
    zeta = delta / math.sqrt(4 * math.pi**2 + delta**2)
    zeta_se = 4 * math.pi**2 / (4 * math.pi**2 + delta**2) ** 1.5 * delta_se
    inertia = m * length * length / 3.0
    root = math.sqrt(k * inertia)
    # damped period from the peak (and trough) times: slope against the cycle number
    times = np.concatenate([pk[:, 0], tr[:, 0]])
    design_t = np.column_stack(
        [np.ones(2 * a.size), np.concatenate([i, i]), np.r_[np.zeros(a.size), np.ones(a.size)]]
    )
    coef_t, *_ = np.linalg.lstsq(design_t, times, rcond=None)
    resid_t = times - design_t @ coef_t
    cov_t = np.linalg.inv(design_t.T @ design_t) * float(np.sum(resid_t**2)) / (times.size - 3)
    period, period_se = float(coef_t[1]), math.sqrt(max(float(cov_t[1, 1]), 0.0))
    # rest offset fitted to the extrema: e_j = o +- C exp(-delta (t_j - t_1) / T), linear in (o, C);
    # the median of the tail is biased while the oscillation is still alive at the end
    decay = np.exp(-delta_fit * (times - times[0]) / period)
    signs = np.r_[np.ones(a.size), -np.ones(a.size)]
    values = np.concatenate([pk[:, 1], tr[:, 1]])
    (shift, _), *_ = np.linalg.lstsq(
        np.column_stack([np.ones_like(decay), signs * decay]), values, rcond=None
    )
    offset += float(shift)
    pk[:, 1] -= shift
    tr[:, 1] -= shift
    omega_d = 2 * math.pi / period
    omega_n = omega_d / math.sqrt(1 - zeta**2)
    omega_model = math.sqrt(k / inertia)
    notes = []
    if abs(delta - delta_fit) > max(3 * math.hypot(delta_se, delta_fit_se), 0.1 * delta):
        notes.append(
            f"two-point decrement {delta:.4g} and log-fit slope {delta_fit:.4g} disagree: "
            "amplitude-dependent damping, drift or noise; inspect the figure or set --cycles"
        )
    if not 0.7 < omega_n / omega_model < 1.3:
        notes.append(
            f"measured natural frequency {omega_n:.4g} rad/s differs from sqrt(k/I) = "
            f"{omega_model:.4g} "
            "rad/s by more than 30 %: check --stiffness, --mass, --length (I = m l^2/3 ignores "
            "tip masses)"
        )
    return DampingFit(
        signal_column=signal_column,
        offset=offset,
        cycles=n,
        peak_times_s=pk[:, 0],
        peak_values=pk[:, 1],
        trough_times_s=tr[:, 0],
        trough_values=tr[:, 1],
        amplitudes=a,
        log_decrement=delta,
        log_decrement_se=delta_se,
        log_decrement_fit=delta_fit,
        log_decrement_fit_se=delta_fit_se,
        log_fit_intercept=float(c0),
        log_fit_r2=r_squared(np.log(a), resid_log),
        damping_ratio=zeta,
        damping_ratio_se=zeta_se,
        stiffness_N_m_per_rad=k,
        mass_kg=m,
        length_m=length,
        inertia_kg_m2=inertia,
        damping_N_m_s_per_rad=2 * zeta * root,
        damping_se_N_m_s_per_rad=2 * zeta_se * root,
        damped_period_s=period,
        damped_period_se_s=period_se,
        damped_frequency_hz=1.0 / period,
        damped_omega_rad_s=omega_d,
        natural_omega_rad_s=omega_n,
        model_omega_rad_s=omega_model,
        notes=tuple(notes),
    )
