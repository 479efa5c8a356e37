"""read_bench_csv: every unusable file gives one readable DataError, never a crash."""

from __future__ import annotations

import contextlib
import hashlib

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tests.unit.characterize.synthetic import write_csv
from undulate import characterize as ch
from undulate.errors import DataError


def test_read_bench_csv_skips_comments_blank_lines_and_extra_columns(tmp_path):
    p = tmp_path / "c.csv"
    p.write_text(
        "# a comment\n\nforce_N, deflection_m ,specimen,notes\n0.1,0.001,A,x\n\n0.2,0.002,B,y\n"
    )
    data = ch.read_bench_csv(p, "stiffness")
    assert data.columns["force_N"].tolist() == [0.1, 0.2]
    assert data.columns["specimen"].tolist() == ["A", "B"]
    assert "notes" not in data.columns
    assert data.line_numbers.tolist() == [4, 6]
    assert data.sha256 == hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.mark.parametrize(
    "kind, content, message",
    [
        ("stiffness", b"", "the file is empty"),
        ("stiffness", b"\n\n# only a comment\n", "the file is empty"),
        ("stiffness", b"force_N,deflection_m\n", "no data rows"),
        ("stiffness", b"force_N,defl\n1,2\n", "missing column(s) deflection_m"),
        ("stiffness", b"Force_N,deflection_m\n1,2\n", "case-sensitive"),
        ("stiffness", b"force_N;deflection_m\n1;2\n", "separated by commas"),
        (
            "stiffness",
            b"force_N,deflection_m\n0.1,abc\n",
            "line 2, column deflection_m: 'abc' is not a number",
        ),
        (
            "stiffness",
            b"force_N,deflection_m\n0.1,0.001\nnan,0.002\n",
            "line 3, column force_N: non-finite",
        ),
        ("stiffness", b"force_N,deflection_m\n0.1,inf\n", "non-finite value 'inf'"),
        ("stiffness", b"force_N,deflection_m\n0.1,1e400\n", "non-finite"),
        ("stiffness", b"force_N,deflection_m\n0.1,1e13\n", "out of range"),
        ("stiffness", b"force_N,deflection_m\n0.1,\n", "empty cell"),
        (
            "stiffness",
            b"force_N,deflection_m\n0.1,0.001,7\n",
            "3 cells, but the header has 2 columns",
        ),
        (
            "stiffness",
            b"force_N,deflection_m,specimen\n0.1,0.001, \n",
            "column specimen: empty cell",
        ),
        ("stiffness", b"force_N,force_N,deflection_m\n1,2,3\n", "duplicate column(s) force_N"),
        ("stiffness", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", "binary content"),
        ("stiffness", b"force_N,deflection_m\n\xff\xfe\xfa,1\n", "not UTF-8 text"),
        ("damping", b"time_s,displacement_m,angle_rad\n0,1,2\n", "ambiguous columns"),
        ("damping", b"time_s,tip_mm\n0,1\n", "missing column(s) displacement_m"),
        ("friction", b"speed_m_s,force_N\n0.01,1\n", "missing column(s) weight_N"),
        ("friction", b"speed_m_s,mu,force_N,weight_N\n0.01,1,1,1\n", "ambiguous columns"),
    ],
)
def test_unusable_files_raise_one_readable_data_error(tmp_path, kind, content, message):
    p = tmp_path / "bad.csv"
    p.write_bytes(content)
    with pytest.raises(DataError) as err:
        ch.read_bench_csv(p, kind)
    assert message in str(err.value)
    assert str(p) in str(err.value)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(DataError, match="not found"):
        ch.read_bench_csv(tmp_path / "nope.csv", "friction")
    with pytest.raises(DataError, match="is a directory"):
        ch.read_bench_csv(tmp_path, "friction")


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(content=st.binary(max_size=400))
def test_random_bytes_never_crash_the_reader(tmp_path, content):
    p = tmp_path / "fuzz.csv"
    p.write_bytes(content)
    for kind in ("stiffness", "damping", "friction"):
        with contextlib.suppress(DataError):
            ch.read_bench_csv(p, kind)


CELLS = st.sampled_from(
    ["0", "1", "-1", "0.001", "0.02", "1e-300", "1e11", "-0.5", "2", "0.1", "0.1", "0.3"]
)


@settings(
    max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(rows=st.lists(st.tuples(CELLS, CELLS, CELLS), min_size=0, max_size=40))
def test_random_numeric_tables_end_in_a_result_or_a_data_error(tmp_path, rows):
    """The whole fit path (no figures): any table either fits or raises DataError."""
    for kind, header in (
        ("stiffness", "force_N,deflection_m,x"),
        ("friction", "speed_m_s,force_N,weight_N"),
        ("damping", "time_s,angle_rad,x"),
    ):
        p = write_csv(tmp_path / f"{kind}.csv", header, rows)
        try:
            d = ch.read_bench_csv(p, kind)
            c = d.columns
            if kind == "stiffness":
                ch.fit_stiffness(c["force_N"], c["deflection_m"], length_m=0.03)
            elif kind == "friction":
                ch.fit_friction(c["speed_m_s"], ch.friction_samples(d))
            else:
                ch.fit_damping(
                    c["time_s"],
                    c["angle_rad"],
                    stiffness_N_m_per_rad=0.02,
                    mass_kg=0.002,
                    length_m=0.03,
                )
        except DataError:
            pass
