"""No marker export, however broken, ends in anything but a DataError: the readers, the
cleaning and the metrics on random CSV-like text (hypothesis, the project's profiles)."""

from __future__ import annotations

import contextlib

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from undulate.config.loading import validate
from undulate.errors import DataError
from undulate.tracks import readers
from undulate.tracks.metrics import measure_trial
from undulate.tracks.schema import TrackSpec
from undulate.tracks.trial import clean

SPEC = validate(
    TrackSpec,
    {
        "body": "default",
        "markers": [{"name": n, "link": i} for i, n in enumerate(["a", "b", "c"], start=1)],
        "scale": {"metres_per_pixel": 1e-3},
        "frame_rate_hz": 10.0,
    },
)
HEADERS = [
    "time_s,marker,x_px,y_px",
    "time_s,marker,x_m,y_m,likelihood",
    "Time (ms);a X (px);a Y (px);b X (px);b Y (px);c X (px);c Y (px)",
    "Time (s),a X,a Y,b X,b Y",
    "scorer,s,s,s,s,s,s\nbodyparts,a,a,a,b,b,b\ncoords,x,y,likelihood,x,y,likelihood",
]
CELL = st.one_of(
    st.sampled_from(["", "nan", "1", "-3.5", "1e3", "0,5", "a", "b", "c", "inf", "x"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-5, 50).map(str),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    header=st.sampled_from(HEADERS),
    rows=st.lists(st.lists(CELL, max_size=8), max_size=30),
    delimiter=st.sampled_from([",", ";", "\t"]),
)
def test_random_exports_are_read_or_refused_with_a_data_error(
    tmp_path_factory, header, rows, delimiter
):
    path = tmp_path_factory.mktemp("fuzz") / "x.csv"
    path.write_text(header + "\n" + "\n".join(delimiter.join(r) for r in rows) + "\n")
    try:
        raw = readers.read_tracks(path, "auto")
        clean(raw, SPEC, path)
    except DataError:
        pass


TIME = st.one_of(
    st.floats(-1e6, 1e6, allow_nan=False),
    st.sampled_from([0.0, 1e-300, 1e300, 0.1, 0.2, 0.2000001]),
)
VALUE = st.one_of(st.floats(-1e300, 1e300, allow_nan=False), st.just(float("nan")))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    rows=st.lists(
        st.tuples(TIME, st.sampled_from(["a", "b", "c", "d"]), VALUE, VALUE), max_size=40
    ),
    sort=st.booleans(),
)
def test_random_plain_tracks_are_cleaned_or_refused_with_a_data_error(tmp_path_factory, rows, sort):
    if sort:
        rows = sorted(rows)
    path = tmp_path_factory.mktemp("fuzz") / "x.csv"
    lines = ["time_s,marker,x_px,y_px"] + [f"{t!r},{m},{x!r},{y!r}" for t, m, x, y in rows]
    path.write_text("\n".join(lines) + "\n")
    spec = SPEC.model_copy(update={"frame_rate_hz": None})
    with contextlib.suppress(DataError):
        measure_trial(clean(readers.read_tracks(path, "auto"), spec, path), spec)
