"""A trial and a simulated run measured by the same code, each metric with an uncertainty.

The marker paths of a body (a trial's, or a run's at the same places) are resampled onto a
uniform grid of whole drive periods (the last whole periods of the record, after
``skip_periods``), then measured by :func:`undulate.metrics.path_measures` (speed, drift,
amplitude of every marker perpendicular to the displacement, stride length) and
:func:`undulate.metrics.body_wave` (first-harmonic phase lags and wavelength of the bending
wave), once over the whole window for the value and once per period for the spread. For the
value, the marker paths are smoothed by :func:`smooth_paths` (a gait at the drive frequency
plus a slow trend, fitted by least squares), since marker noise would widen a range by about
two noise standard deviations; the speed, net speed and drift are those of the raw centre
of mass, the run's own definition (its end points over the window). The
uncertainty of a value is the standard error of its per-period values,
``std(ddof=1) / sqrt(n_periods)``. Several trials of one body combine into the mean of their
values and the standard error of that mean across trials.

Markers at link centres or joint points give no link angle, so the body wave is measured on the
chords between neighbouring markers: the bending at each interior marker is the change of chord
angle there, and its phase lags and the wave they make are those of ``body_wave``. For a run the
same chords are taken between the same places, so trial and run are measured alike (the run's own
``summary.json`` uses the joint angles, which differ slightly).

The drive period is given (``drive_period_s``) or estimated from the head marker's lateral
motion relative to the centre of mass: the peak of its periodogram, refined to the frequency
whose harmonics (plus a trend) fit that motion best.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from undulate import friction_laws, storage
from undulate.errors import DataError
from undulate.metrics import body_wave, path_measures

SAMPLES_PER_PERIOD = 100
MIN_PERIODS = 2
HARMONICS = 12  # of the drive frequency kept by smooth_paths (a trapezoid drive needs several)
TREND_DEGREE = 3  # of the slow drift over the window


@dataclass(frozen=True)
class MarkerSet:
    """Paths of markers on one body, tail to head, sampled at ``t_s``."""

    t_s: np.ndarray  # (F,)
    xy_m: np.ndarray  # (F, K, 2)
    com_m: np.ndarray  # (F, 2)
    keys: tuple[str, ...]
    arc_length_m: tuple[float, ...]
    body_length_m: float


@dataclass(frozen=True)
class Estimate:
    """A value with the standard error of its per-period values (NaN with one period)."""

    value: float
    se: float

    def scaled(self, factor: float) -> Estimate:
        return Estimate(self.value * factor, self.se * abs(factor))


@dataclass(frozen=True)
class TrackMetrics:
    """What a trial (or a run measured like one) says, each value with its standard error."""

    period_s: float
    period_source: str
    n_periods: int
    samples_per_period: int
    keys: tuple[str, ...]
    arc_length_m: tuple[float, ...]
    scalars: dict[str, Estimate]  # speed_mm_s, net_speed_mm_s, drift_rad, stride_length_mm, ...
    amplitudes_mm: tuple[Estimate, ...]  # per marker, tail to head
    phase_lags_rad: tuple[Estimate, ...]  # per interior marker, tail to head
    notes: list[str] = field(default_factory=list)

    def flat(self) -> dict[str, float]:
        """One column per value and one ``*_se`` column per standard error."""
        out: dict[str, float] = {}

        def put(name: str, unit: str, est: Estimate) -> None:
            out[f"{name}{unit}"] = est.value
            out[f"{name}_se{unit}"] = est.se

        for name, est in self.scalars.items():
            base, unit = split_unit(name)
            put(base, unit, est)
        for key, est in zip(self.keys, self.amplitudes_mm, strict=True):
            put(f"amplitude_{key}", "_mm", est)
        for key, est in zip(self.keys[1:-1], self.phase_lags_rad, strict=True):
            put(f"phase_lag_{key}", "_rad", est)
        return out

    def as_dict(self) -> dict[str, Any]:
        return {
            **self.flat(),
            "period_s": self.period_s,
            "period_source": self.period_source,
            "n_periods": self.n_periods,
            "samples_per_period": self.samples_per_period,
            "marker_places": list(self.keys),
            "arc_length_mm": [1e3 * s for s in self.arc_length_m],
            "notes": list(self.notes),
        }

    def units(self) -> dict[str, str]:
        return storage.column_units(list(self.as_dict()))

    def report_lines(self) -> list[str]:
        s = self.scalars

        def pm(est: Estimate, fmt: str = ".2f") -> str:
            return f"{est.value:{fmt}} +- {est.se:.2g}"

        amps = ", ".join(f"{a.value:.2f}" for a in self.amplitudes_mm)
        amp_se = max((a.se for a in self.amplitudes_mm), default=math.nan)
        return [
            f"drive period     {self.period_s:.4f} s ({self.period_source}), "
            f"{self.n_periods} whole periods measured",
            f"speed            {pm(s['speed_mm_s'])} mm/s (net {s['net_speed_mm_s'].value:.2f}, "
            f"drift {math.degrees(s['drift_rad'].value):+.2f} deg)",
            f"amplitudes       {amps} mm (tail -> head, {', '.join(self.keys)}; "
            f"se <= {amp_se:.2g})",
            f"stride length    {pm(s['stride_length_mm'])} mm per period;  Froude "
            f"{pm(s['froude'], '.4f')}",
            f"body wave        phase lag {pm(s['phase_lag_rad'])} rad, wavelength "
            f"{pm(s['body_wavelength_mm'], '.0f')} mm, "
            f"{s['waves_on_body'].value:.2f} waves on the body",
        ]


def split_unit(name: str) -> tuple[str, str]:
    for unit in ("_mm_s", "_mm", "_rad"):
        if name.endswith(unit):
            return name[: -len(unit)], unit
    return name, ""


def estimate_period(markers: MarkerSet) -> float:
    """The drive period from the head marker's lateral motion about the centre of mass [s]."""
    from scipy.optimize import minimize_scalar  # lazy: scipy, slow to import

    t = markers.t_s - markers.t_s[0]
    rel = markers.xy_m[:, -1] - markers.com_m
    disp = markers.com_m[-1] - markers.com_m[0]
    chord = markers.xy_m[:, -1] - markers.xy_m[:, 0]
    along = disp if np.hypot(*disp) > 0 else chord.mean(axis=0)
    along = along / np.hypot(*along)
    lateral = rel @ np.array([-along[1], along[0]])
    lateral = lateral - lateral.mean()
    duration = float(t[-1])
    dt = float(np.median(np.diff(t)))
    if not np.any(lateral):
        raise DataError("the head marker does not move sideways: give drive_period_s")

    # coarse: the periodogram on a grid 8x finer than the record's resolution, at least two
    # periods in the record; fine: the frequency whose harmonics (plus a trend) fit the motion
    # best, which a short record's leakage does not bias as it does the periodogram's peak
    w_min, w_max = 2.0 * 2.0 * math.pi / duration, math.pi / dt
    grid = np.linspace(w_min, w_max, max(64, int(8 * (w_max - w_min) * duration / (2 * math.pi))))
    spectrum = np.abs(np.exp(-1j * np.outer(grid, t)) @ lateral)
    best = float(grid[int(np.argmax(spectrum))])
    step = float(grid[1] - grid[0])
    n_harm = max(1, min(HARMONICS, int(math.pi / dt / best) - 1))

    def misfit(omega: float) -> float:
        h = np.arange(1, n_harm + 1)
        basis = np.hstack(
            [
                np.vander(t / duration, TREND_DEGREE + 1),
                np.cos(omega * np.outer(t, h)),
                np.sin(omega * np.outer(t, h)),
            ]
        )
        coef, *_ = np.linalg.lstsq(basis, lateral, rcond=None)
        return float(np.sum((lateral - basis @ coef) ** 2))

    res = minimize_scalar(
        misfit, bounds=(best - step, best + step), method="bounded", options={"xatol": 1e-9}
    )
    return 2.0 * math.pi / float(res.x)


def _resample(markers: MarkerSet, t_new: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    from scipy.interpolate import CubicSpline  # lazy: scipy, slow to import

    xy = CubicSpline(markers.t_s, markers.xy_m, axis=0)(t_new)
    com = CubicSpline(markers.t_s, markers.com_m, axis=0)(t_new)
    return xy, com


def smooth_paths(t: np.ndarray, xy: np.ndarray, period_s: float) -> np.ndarray:
    """Least-squares fit of every coordinate over the window by a periodic gait (harmonics
    ``1 .. HARMONICS`` of the drive frequency) plus a polynomial trend of ``TREND_DEGREE``:
    the paths without marker noise. ``xy`` (M, ...) any coordinates sampled at ``t``."""
    tau = (t - t[0]) / (t[-1] - t[0]) * 2.0 - 1.0  # the trend on [-1, 1], well conditioned
    w = 2.0 * math.pi / period_s
    h = np.arange(1, HARMONICS + 1)
    basis = np.hstack(
        [
            np.vander(tau, TREND_DEGREE + 1),
            np.cos(w * np.outer(t, h)),
            np.sin(w * np.outer(t, h)),
        ]
    )
    flat = xy.reshape(xy.shape[0], -1)
    coef, *_ = np.linalg.lstsq(basis, flat, rcond=None)
    return (basis @ coef).reshape(xy.shape)


def _se(values: np.ndarray) -> float:
    values = np.asarray(values, dtype=float)
    if values.size < 2 or np.isnan(values).any():
        return math.nan
    return float(np.std(values, ddof=1) / math.sqrt(values.size))


def _chords(xy: np.ndarray) -> np.ndarray:
    d = xy[:, 1:] - xy[:, :-1]
    return np.unwrap(np.arctan2(d[..., 1], d[..., 0]), axis=0)


def _window_measures(
    t: np.ndarray,
    xy: np.ndarray,
    com: np.ndarray,
    spp: int,
    period: float,
    arc: np.ndarray,
    body_length: float,
) -> dict[str, Any]:
    """Every measure over one window of whole periods (both ends included)."""
    n = (t.size - 1) // spp
    path = path_measures(com, xy, xy, spp, n * period)
    out: dict[str, Any] = {
        "speed_mm_s": 1e3 * path.speed_m_s,
        "net_speed_mm_s": 1e3 * path.net_speed_m_s,
        "drift_rad": path.drift_rad,
        "stride_length_mm": 1e3 * path.stride_length_m,
        "amplitudes_mm": 1e3 * path.centre_amplitudes_m,
    }
    if xy.shape[1] >= 3:
        wave = body_wave(t[:-1], _chords(xy[:-1]), np.diff(arc), 2.0 * math.pi / period)
        k = wave.wave_number_rad_m
        out.update(
            phase_lag_rad=wave.phase_lag_rad,
            phase_lags_rad=np.asarray(wave.phase_lags_rad),
            body_wavelength_mm=1e3 * wave.body_wavelength_m,
            waves_on_body=k * body_length / (2.0 * math.pi),
        )
    else:
        out.update(
            phase_lag_rad=math.nan,
            phase_lags_rad=np.array([]),
            body_wavelength_mm=math.nan,
            waves_on_body=math.nan,
        )
    return out


def window(
    markers: MarkerSet,
    period_s: float,
    *,
    skip_periods: float = 0.0,
    last_periods: int | None = None,
    samples_per_period: int = SAMPLES_PER_PERIOD,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The last whole periods of a record (after ``skip_periods``, at most ``last_periods``),
    resampled uniformly: times (n spp + 1,), markers (., K, 2), centre of mass (., 2)."""
    t0, t_end = float(markers.t_s[0]) + skip_periods * period_s, float(markers.t_s[-1])
    n = math.floor((t_end - t0) / period_s + 1e-9)
    if last_periods is not None:
        n = min(n, last_periods)
    if n < MIN_PERIODS:
        raise DataError(
            f"the record holds {max(n, 0)} whole drive periods of {period_s:.4g} s after "
            f"skip_periods {skip_periods:g}; at least {MIN_PERIODS} are needed"
        )
    spp = samples_per_period
    t = t_end - n * period_s + np.arange(n * spp + 1) * (period_s / spp)
    t[-1] = t_end
    xy, com = _resample(markers, t)
    return t, xy, com


def measure(
    markers: MarkerSet,
    *,
    period_s: float | None = None,
    skip_periods: float = 0.0,
    last_periods: int | None = None,
    samples_per_period: int = SAMPLES_PER_PERIOD,
    mu_n_max: float | None = None,
    gravity_m_s2: float = 9.81,
) -> TrackMetrics:
    """Measure marker paths over the last whole periods (see the module docstring)."""
    notes: list[str] = []
    if period_s is None:
        period, source = estimate_period(markers), "estimated from the head's lateral motion"
    else:
        period, source = float(period_s), "given"
    t, xy, com = window(
        markers,
        period,
        skip_periods=skip_periods,
        last_periods=last_periods,
        samples_per_period=samples_per_period,
    )
    spp = samples_per_period
    n = (t.size - 1) // spp
    arc = np.asarray(markers.arc_length_m)
    # the values: the whole window of the smoothed paths (noise would widen a range and tilt
    # the lateral axis), but the speed, net speed and drift of the raw centre of mass, the run's
    # own definition (its end points over the window); the spread: the raw paths per period
    smooth_xy, smooth_com = smooth_paths(t, xy, period), smooth_paths(t, com, period)
    whole = _window_measures(t, smooth_xy, smooth_com, spp, period, arc, markers.body_length_m)
    raw = path_measures(com, xy, xy, spp, n * period)
    whole["speed_mm_s"], whole["net_speed_mm_s"] = 1e3 * raw.speed_m_s, 1e3 * raw.net_speed_m_s
    whole["drift_rad"] = raw.drift_rad
    per = [
        _window_measures(
            t[j * spp : (j + 1) * spp + 1],
            xy[j * spp : (j + 1) * spp + 1],
            com[j * spp : (j + 1) * spp + 1],
            spp,
            period,
            arc,
            markers.body_length_m,
        )
        for j in range(n)
    ]

    def est(name: str) -> Estimate:
        return Estimate(float(whole[name]), _se(np.array([p[name] for p in per])))

    scalars = {
        name: est(name)
        for name in (
            "speed_mm_s",
            "net_speed_mm_s",
            "drift_rad",
            "stride_length_mm",
            "phase_lag_rad",
            "body_wavelength_mm",
            "waves_on_body",
        )
    }
    if mu_n_max is not None and mu_n_max > 0:
        stride = scalars["stride_length_mm"]
        scalars["froude"] = stride.scaled(1e-3 / (mu_n_max * period**2 * gravity_m_s2))
    else:
        scalars["froude"] = Estimate(math.nan, math.nan)
        notes.append("Froude number: no substrate given (mu_n,max unknown)")
    amplitudes = tuple(
        Estimate(float(a), _se(np.array([p["amplitudes_mm"][k] for p in per])))
        for k, a in enumerate(whole["amplitudes_mm"])
    )
    lags = tuple(
        Estimate(float(v), _se(np.array([p["phase_lags_rad"][k] for p in per])))
        for k, v in enumerate(whole["phase_lags_rad"])
    )
    return TrackMetrics(
        period_s=period,
        period_source=source,
        n_periods=n,
        samples_per_period=spp,
        keys=markers.keys,
        arc_length_m=markers.arc_length_m,
        scalars=scalars,
        amplitudes_mm=amplitudes,
        phase_lags_rad=lags,
        notes=notes,
    )


def substrate_mu_n_max(substrate: Any, markers: MarkerSet) -> float:
    """``mu_n,max`` of a substrate (docs/model.md §7); a ``linear`` law is taken at the largest
    marker speed, an upper bound of the normal speed the model uses."""
    v = np.diff(markers.xy_m, axis=0) / np.diff(markers.t_s)[:, None, None]
    return friction_laws.mu_max(substrate.normal, float(np.hypot(v[..., 0], v[..., 1]).max()))


def has_every_centre(keys: tuple[str, ...] | list[str], n_links: int) -> bool:
    return {f"c{i}" for i in range(1, n_links + 1)} <= set(keys)


def com_from_markers(xy: np.ndarray, keys: tuple[str, ...], masses: list[float]) -> np.ndarray:
    """The centre of mass when every link carries a centre marker (mass-weighted mean of the
    centres, exactly the model's), otherwise the plain mean of the markers (an estimate)."""
    n = len(masses)
    if has_every_centre(keys, n):
        idx = [keys.index(f"c{i}") for i in range(1, n + 1)]
        w = np.asarray(masses) / float(np.sum(masses))
        return np.einsum("fkd,k->fd", xy[:, idx], w)
    return xy.mean(axis=1)


def marker_set_from_frame(
    frame: Any,
    keys: tuple[str, ...],
    arc_length_m: tuple[float, ...],
    masses_kg: list[float],
    body_length_m: float,
) -> MarkerSet:
    """The markers ``keys`` (``c{i}``, ``p{j}``) of a trajectory table (a trial's or a run's)."""

    missing = [k for k in keys if f"x_{k}_m" not in frame.columns]
    if missing:
        raise DataError(f"the trajectory table has no columns x_{missing[0]}_m, y_{missing[0]}_m")
    xy = np.stack(
        [
            np.stack([frame[f"x_{k}_m"].to_numpy(), frame[f"y_{k}_m"].to_numpy()], axis=1)
            for k in keys
        ],
        axis=1,
    )
    return MarkerSet(
        t_s=frame["time_s"].to_numpy(dtype=float),
        xy_m=xy,
        com_m=com_from_markers(xy, keys, masses_kg),
        keys=tuple(keys),
        arc_length_m=tuple(arc_length_m),
        body_length_m=body_length_m,
    )


def measure_trial(trial: Any, spec: Any) -> TrackMetrics:
    """A cleaned trial (:class:`undulate.tracks.trial.CleanTrial`) measured with its settings."""
    markers = marker_set_from_frame(
        trial.frame,
        trial.keys,
        trial.arc_length_m,
        spec.body.masses_kg(),
        float(sum(spec.body.lengths_m())),
    )
    mu = substrate_mu_n_max(spec.substrate, markers) if spec.substrate is not None else None
    return measure(
        markers,
        period_s=spec.drive_period_s,
        skip_periods=spec.skip_periods,
        mu_n_max=mu,
        gravity_m_s2=spec.gravity_m_s2,
    )


def combine(trials: list[dict[str, float]]) -> dict[str, Estimate]:
    """Trials of one body (their ``flat()`` values): the mean of each value and the standard
    error of that mean across trials; one trial keeps its own standard error."""
    if not trials:
        return {}
    names = [k for k in trials[0] if "_se" not in k and all(k in t for t in trials)]
    out: dict[str, Estimate] = {}
    for name in names:
        values = np.array([t[name] for t in trials], dtype=float)
        if len(trials) == 1:
            base, unit = split_unit(name)
            out[name] = Estimate(
                float(values[0]), float(trials[0].get(f"{base}_se{unit}", math.nan))
            )
        else:
            out[name] = Estimate(float(values.mean()), _se(values))
    return out
