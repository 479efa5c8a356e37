"""One definition per waveform shape: the registry, the config union and the kernel agree."""

from __future__ import annotations

import typing

import numpy as np
import pytest

from tests.conftest import load_experiment, packed
from undulate import config as cfg
from undulate import waveforms
from undulate.physics import layout as L
from undulate.physics.actuation import waveform

_phase = np.linspace(0, 2 * np.pi, 40, endpoint=False)
TABLE = cfg.TableWave(
    shape="table",
    phase_rad=list(_phase),
    angle_rad=list(0.2 + 0.4 * np.sin(_phase - 0.5) + 0.07 * np.sin(2 * _phase)),
)
EXAMPLES = {
    "trapezoid": cfg.TrapezoidWave(shape="trapezoid", beta=3.0),
    "sine": cfg.SineWave(shape="sine"),
    "table": TABLE,
    "square": cfg.SquareWave(shape="square", beta=25.0),
}


def test_the_registry_the_config_union_and_the_codes_name_the_same_shapes():
    union = typing.get_args(typing.get_args(cfg.Waveform)[0])
    assert set(union) == set(cfg.WAVE_MODELS) == {d.model for d in waveforms.WAVEFORMS.values()}
    for shape, d in waveforms.WAVEFORMS.items():
        assert d.shape == shape
        assert typing.get_args(d.model.model_fields["shape"].annotation) == (shape,)
    codes = [d.code for d in waveforms.WAVEFORMS.values()]
    assert len(set(codes)) == len(codes)
    assert set(codes) == {v for k, v in vars(L).items() if k.startswith("WAVE_")}
    assert set(EXAMPLES) == set(waveforms.WAVEFORMS)


@pytest.mark.parametrize("shape", sorted(waveforms.WAVEFORMS))
def test_numpy_and_compiled_evaluations_agree(shape):
    wave = EXAMPLES[shape]
    d = waveforms.WAVEFORMS[shape]
    servo = "actuation.servo={model: rate_limited, time_constant_s: 0.01, max_rate_rad_s: 10.0}"
    exp = load_experiment(servo).model_copy(
        update={"actuation": load_experiment(servo).actuation.model_copy(update={"waveform": wave})}
    )
    p = packed(exp)
    o = int(p[L.I_ACT])
    assert L.unpack(p)["actuation"]["wave"] == d.code
    s = np.linspace(-7.0, 13.0, 2001)
    w, dw, ddw = waveforms.evaluate(wave, s)
    compiled = np.array([waveform(si, p, o) for si in s])
    for k, ref in enumerate((w, dw, ddw)):
        scale = max(1.0, float(np.max(np.abs(ref))))
        np.testing.assert_allclose(compiled[:, k], ref, rtol=0, atol=1e-12 * scale)
    # every shape is periodic, odd about a rising zero at s = 0 (table: zero and rising), peak 1
    assert abs(w[np.argmin(np.abs(s))]) < 1e-2 and np.max(np.abs(w)) == pytest.approx(1.0, abs=1e-3)


def test_the_derivatives_are_the_derivatives():
    s = np.linspace(0.0, 2 * np.pi, 4001)
    h = s[1] - s[0]
    for shape, wave in EXAMPLES.items():
        w, dw, ddw = waveforms.evaluate(wave, s)
        scale = np.max(np.abs(ddw))
        np.testing.assert_allclose(
            np.gradient(w, h)[2:-2], dw[2:-2], atol=2e-4 * scale, err_msg=shape
        )
        np.testing.assert_allclose(
            np.gradient(dw, h)[2:-2], ddw[2:-2], atol=5e-3 * scale, err_msg=shape
        )


def test_square_needs_a_physical_servo():
    with pytest.raises(cfg.ConfigError) as info:
        load_experiment("actuation.waveform={shape: square}")
    (line,) = [ln.strip() for ln in str(info.value).splitlines()[1:] if ln.strip()]
    assert line.startswith("actuation:") and "physical servo" in line
    assert waveforms.WAVEFORMS["square"].needs_physical_servo
    assert not any(d.needs_physical_servo for k, d in waveforms.WAVEFORMS.items() if k != "square")
