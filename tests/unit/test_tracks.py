"""Marker exports in, trial metrics out: readers, cleaning, period estimate and the metrics of
known paths (undulate.tracks)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from undulate.config.loading import validate
from undulate.errors import ConfigError, DataError
from undulate.tracks import readers
from undulate.tracks.metrics import MarkerSet, combine, estimate_period, measure, measure_trial
from undulate.tracks.schema import TrackSpec, key_arc_length_m, marker_key
from undulate.tracks.trial import clean

N = 5
LENGTH = 0.287


def spec(**extra):
    doc = {
        "body": "default",
        "markers": [{"name": f"m{i}", "link": i} for i in range(1, N + 1)],
        "scale": {"metres_per_pixel": 1e-3},
        **extra,
    }
    return validate(TrackSpec, doc)


def travelling(t, *, speed=0.02, amp=0.004, period=0.4, lag=0.6, heading=0.0):
    """Link centres gliding at ``speed`` along ``heading`` with a lateral wave travelling from
    head to tail: centre k at arc s_k, lateral amp sin(w t - lag (N - k))."""
    w = 2 * math.pi / period
    s = np.array([key_arc_length_m(f"c{i}", [LENGTH / N] * N) for i in range(1, N + 1)])
    along = speed * t[:, None] + s[None, :]
    lateral = amp * np.sin(w * t[:, None] - lag * (N - 1 - np.arange(N))[None, :])
    c, sn = math.cos(heading), math.sin(heading)
    xy = np.stack([c * along - sn * lateral, sn * along + c * lateral], axis=2)
    return xy, s


def marker_set(t, xy, s):
    return MarkerSet(
        t, xy, xy.mean(axis=1), tuple(f"c{i}" for i in range(1, N + 1)), tuple(s), LENGTH
    )


def test_marker_places_and_arc_lengths():
    assert [marker_key(2, a) for a in ("centre", "tail_end", "head_end")] == ["c2", "p1", "p2"]
    lengths = [0.1, 0.2, 0.3]
    assert key_arc_length_m("p0", lengths) == 0.0
    assert key_arc_length_m("c2", lengths) == pytest.approx(0.2)
    assert key_arc_length_m("p3", lengths) == pytest.approx(0.6)


def test_track_yaml_refuses_unknown_keys_two_scales_and_markers_off_the_body():
    with pytest.raises(ConfigError, match="scael"):
        spec(scael=1)
    with pytest.raises(ConfigError, match="exactly one"):
        spec(scale={"metres_per_pixel": 1e-3, "calibration": {"length_m": 1, "length_px": 2}})
    with pytest.raises(ConfigError, match="6 but the body has 5 links"):
        validate(
            TrackSpec,
            {"body": "default", "markers": [{"name": "a", "link": 1}, {"name": "b", "link": 6}]},
        )
    cal = spec(scale={"calibration": {"length_m": 0.5, "length_px": 1000.0}})
    assert cal.scale.m_per_px() == pytest.approx(5e-4)


def test_measure_recovers_speed_amplitude_stride_of_known_paths():
    t = np.linspace(0.0, 4.0, 401)  # ten whole periods
    xy, s = travelling(t, heading=0.3)
    m = measure(marker_set(t, xy, s), period_s=0.4)
    assert m.n_periods == 10
    assert m.scalars["speed_mm_s"].value == pytest.approx(20.0, rel=1e-6)
    assert m.scalars["stride_length_mm"].value == pytest.approx(8.0, rel=1e-6)
    for a in m.amplitudes_mm:
        assert a.value == pytest.approx(4.0, rel=1e-3)
    assert m.scalars["speed_mm_s"].se < 1e-6  # every period alike
    # the wave travels from head to tail: the tail-side marker lags
    assert m.scalars["phase_lag_rad"].value > 0


def test_period_estimate_of_the_head_motion():
    t = np.arange(0, 3.0, 1 / 60)
    xy, s = travelling(t, period=0.37)
    rng = np.random.default_rng(0)
    xy = xy + rng.normal(0, 1e-4, xy.shape)
    assert estimate_period(marker_set(t, xy, s)) == pytest.approx(0.37, rel=2e-3)


def test_too_short_a_record_is_refused():
    t = np.arange(0, 0.7, 0.01)
    xy, s = travelling(t)
    with pytest.raises(DataError, match="1 whole drive periods"):
        measure(marker_set(t, xy, s), period_s=0.4)


def test_combine_gives_mean_and_standard_error_across_trials():
    out = combine(
        [{"speed_mm_s": 10.0, "speed_se_mm_s": 0.1}, {"speed_mm_s": 12.0, "speed_se_mm_s": 0.1}]
    )
    assert out["speed_mm_s"].value == 11.0
    assert out["speed_mm_s"].se == pytest.approx(1.0)  # std 1.414 / sqrt 2
    one = combine([{"speed_mm_s": 10.0, "speed_se_mm_s": 0.3}])
    assert one["speed_mm_s"].se == 0.3


def _write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_readers_of_the_three_formats(tmp_path):
    plain = _write(tmp_path, "p.csv", "# c\ntime_s,marker,x_px,y_px\n0,a,1,2\n0,b,3,4\n0.1,a,5,6\n")
    raw = readers.read_tracks(plain, "auto")
    assert raw.format == "plain" and raw.m_per_unit is None
    assert np.isnan(raw.positions["b"][1]).all() and raw.positions["a"][1].tolist() == [5, 6]

    kin = _write(tmp_path, "k.csv", "Time (ms);a X (mm);a Y (mm);\n0;1,5;2;\n10;;\n20;3;4\n")
    raw = readers.read_tracks(kin, "auto")
    assert raw.format == "kinovea" and raw.m_per_unit == 1e-3
    assert raw.time_s.tolist() == [0.0, 0.01, 0.02] and raw.positions["a"][0].tolist() == [1.5, 2]
    assert np.isnan(raw.positions["a"][1]).all()

    dlc = _write(
        tmp_path,
        "d.csv",
        "scorer,s,s,s\nbodyparts,a,a,a\ncoords,x,y,likelihood\n0,1,2,0.9\n1,3,4,0.1\n",
    )
    raw = readers.read_tracks(dlc, "auto")
    assert raw.format == "deeplabcut" and raw.frame.tolist() == [0, 1]
    assert raw.likelihood["a"].tolist() == [0.9, 0.1]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("time_s,marker,x,y\n0,a,1,1\n", "missing x_px,y_px"),
        ("time_s,marker,x_px,y_px\n0,a,1,1\n0.2,a,1,1\n0.1,a,1,1\n", "not increasing at line 4"),
        ("Time (ms),a X,a Y\n0,1,1\n0,1,1\n", "not increasing"),
        ("Time (ms),a X,b Y\n0,1,1\n1,1,1\n", "has no"),
        ("Frame,a X,a Y\n0,1,1\n", "first column must be the time"),
        ("scorer,s\nindividuals,i\nbodyparts,a\ncoords,x\n0,1\n", "multi-animal"),
        ("time_s,marker,x_px,y_px\n0,a,1,oops\n", "'oops' is not a number"),
    ],
)
def test_bad_files_are_one_data_error(tmp_path, text, message):
    path = _write(tmp_path, "bad.csv", text)
    with pytest.raises(DataError, match=message):
        readers.read_tracks(path, "auto")


def test_size_is_bounded_before_parsing(tmp_path, monkeypatch):
    path = tmp_path / "long.csv"
    path.write_bytes(b"time_s,marker,x_px,y_px\n" + b"0\n" * (readers.MAX_ROWS + 1))
    with pytest.raises(DataError, match="lines, more than"):
        readers.read_tracks(path, "auto")
    monkeypatch.setattr(readers, "MAX_TRACK_BYTES", 100)
    with pytest.raises(DataError, match="larger than"):
        readers.read_tracks(path, "auto")


def _raw(t, xy_px):
    return readers.RawTracks(
        format="plain",
        positions={f"m{i + 1}": xy_px[:, i].copy() for i in range(N)},
        time_s=t,
    )


def test_clean_removes_tilt_scale_and_fills_short_gaps(tmp_path):
    t = np.arange(0, 2.0, 0.01)
    xy, _ = travelling(t, heading=math.radians(25))
    px = xy / 1e-3
    px[50:53, 2] = np.nan  # three dropped points of one marker
    keep = np.ones(t.size, bool)
    keep[100:102] = False  # two dropped frames
    trial = clean(_raw(t[keep], px[keep]), spec(), tmp_path / "x.csv")
    f = trial.frame
    assert len(f) == t.size and f["n_filled"].sum() == 3 + 2 * N
    assert trial.report["camera_tilt_rad"] == pytest.approx(math.radians(25), abs=0.01)
    # rotated onto +x: the body advances along x, not y
    assert f["x_com_m"].iloc[-1] - f["x_com_m"].iloc[0] == pytest.approx(0.04 - 0.0002, abs=2e-3)
    assert abs(f["y_com_m"].iloc[-1] - f["y_com_m"].iloc[0]) < 2e-3
    # filled points lie on the path
    ref = clean(_raw(t, xy / 1e-3), spec(), tmp_path / "x.csv").frame
    assert np.allclose(f["y_c3_m"], ref["y_c3_m"], atol=2e-5)


def test_clean_refuses_long_gaps_missing_markers_and_no_scale(tmp_path):
    t = np.arange(0, 2.0, 0.01)
    xy, _ = travelling(t)
    px = xy / 1e-3
    gap = px.copy()
    gap[40:80, 1] = np.nan
    with pytest.raises(DataError, match="'m2' is missing for 40 frames"):
        clean(_raw(t, gap), spec(), tmp_path / "x.csv")
    gone = px.copy()
    gone[:, 4] = np.nan
    with pytest.raises(DataError, match="'m5' is missing in every frame"):
        clean(_raw(t, gone), spec(), tmp_path / "x.csv")
    with pytest.raises(DataError, match="no scale"):
        clean(_raw(t, px), spec(scale=None), tmp_path / "x.csv")
    raw = _raw(t, px)
    del raw.positions["m4"]
    with pytest.raises(DataError, match="'m4' of the track YAML is not in the file"):
        clean(raw, spec(), tmp_path / "x.csv")
    with pytest.raises(DataError, match="time column steps by"):
        clean(_raw(t, px), spec(frame_rate_hz=50.0), tmp_path / "x.csv")


def test_kinovea_time_needs_its_unit(tmp_path):
    path = _write(tmp_path, "k.csv", "Time,a X,a Y\n0,1,1\n10,1,1\n")
    with pytest.raises(DataError, match="'Time \\(ms\\)' or 'Time \\(s\\)'"):
        readers.read_tracks(path, "kinovea")


def test_a_failure_while_writing_leaves_a_trial_folder_that_is_never_read(tmp_path, monkeypatch):
    from undulate import storage
    from undulate.errors import StorageError
    from undulate.tracks import trial as trial_module
    from undulate.tracks.compare import load_trial

    t = np.arange(0, 2.0, 0.01)
    xy, _ = travelling(t)
    lines = ["time_s,marker,x_px,y_px"] + [
        f"{t[f]:.3f},m{k + 1},{xy[f, k, 0] / 1e-3:.3f},{xy[f, k, 1] / 1e-3:.3f}"
        for f in range(t.size)
        for k in range(N)
    ]
    csv = _write(tmp_path, "p.csv", "\n".join(lines) + "\n")
    spec_path = _write(
        tmp_path,
        "s.yaml",
        "body: default\nmarkers:\n"
        + "".join(f"  - {{name: m{i}, link: {i}}}\n" for i in range(1, N + 1))
        + "scale: {metres_per_pixel: 0.001}\n",
    )
    real = storage.write_json

    def fail_on_provenance(path, data):
        if path.name == "provenance.json":
            raise StorageError("disk full")
        return real(path, data)

    monkeypatch.setattr(storage, "write_json", fail_on_provenance)
    out = tmp_path / "trial"
    with pytest.raises(StorageError, match="disk full"):
        trial_module.import_trial(tracks_path=csv, spec_path=spec_path, out_dir=out)
    storage.settle_claims("failed", "disk full")  # what the command line does on an error
    assert storage.read_manifest(out).status == "failed"
    with pytest.raises(DataError, match="not a finished trial folder"):
        load_trial(out)
    monkeypatch.setattr(storage, "write_json", real)
    result = trial_module.import_trial(tracks_path=csv, spec_path=spec_path, out_dir=out)
    assert storage.read_manifest(out).status == "finished"
    assert (out / "provenance.json").is_file()
    assert result.metrics.scalars["speed_mm_s"].value == pytest.approx(20.0, rel=1e-3)


@settings(max_examples=25, deadline=None)
@given(
    heading=st.floats(-math.pi, math.pi),
    m_per_px=st.floats(1e-5, 1e-2),
    t0=st.floats(0.0, 1e3),
    y_down=st.booleans(),
)
def test_import_and_metrics_do_not_depend_on_camera_tilt_scale_clock_or_y_axis(
    tmp_path_factory, heading, m_per_px, t0, y_down
):
    t = np.arange(0, 2.41, 0.01)
    xy, _ = travelling(t, heading=heading)
    px = xy / m_per_px
    if y_down:
        px[..., 1] *= -1.0
    raw = _raw(t0 + t, px)
    s = spec(
        scale={"metres_per_pixel": m_per_px}, y_axis="down" if y_down else "up", drive_period_s=0.4
    )
    m = measure_trial(clean(raw, s, tmp_path_factory.mktemp("x") / "x.csv"), s)
    assert m.scalars["speed_mm_s"].value == pytest.approx(20.0, rel=1e-4)
    assert m.scalars["drift_rad"].value == pytest.approx(0.0, abs=1e-4)
    for a in m.amplitudes_mm:
        assert a.value == pytest.approx(4.0, rel=2e-3)
