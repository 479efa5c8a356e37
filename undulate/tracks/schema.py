"""The track-import YAML: which marker sits where on the body, the scale and the frame rate.

Strict like every undulate config (``undulate.config.schema.base.Model``): unknown keys are
refused, numbers carry their unit in their name.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from undulate.config.schema.base import Model
from undulate.config.schema.run import BodyRef, SubstrateRef

MAX_MARKERS = 64
MARKER_PLACES = ("centre", "tail_end", "head_end")


class Calibration(Model):
    """A length seen in the image: ``length_m`` in the world spans ``length_px`` pixels."""

    length_m: float = Field(gt=0.0, le=1e3, description="[m]")
    length_px: float = Field(gt=0.0, le=1e6, description="[px]")


class Scale(Model):
    """Pixels to metres: give exactly one of ``metres_per_pixel`` or ``calibration``."""

    metres_per_pixel: float | None = Field(None, gt=0.0, le=1.0, description="[m/px]")
    calibration: Calibration | None = None

    @model_validator(mode="after")
    def _one_of(self) -> Scale:
        if (self.metres_per_pixel is None) == (self.calibration is None):
            raise ValueError("give exactly one of metres_per_pixel or calibration")
        return self

    def m_per_px(self) -> float:
        if self.metres_per_pixel is not None:
            return self.metres_per_pixel
        assert self.calibration is not None
        return self.calibration.length_m / self.calibration.length_px


class Marker(Model):
    """One tracked marker: its name in the export and where it sits on the body."""

    name: str = Field(min_length=1, max_length=64, description="column or body-part name")
    link: int = Field(ge=1, le=50, description="link number, 1 = tail")
    at: Literal["centre", "tail_end", "head_end"] = "centre"


class TrackSpec(Model):
    """How to read one trial's marker export (see docs/experiments.md)."""

    format: Literal["auto", "plain", "kinovea", "deeplabcut"] = "auto"
    body: BodyRef = Field(description="a shipped body name, a path to a body .yaml, or inline")
    markers: list[Marker] = Field(min_length=2, max_length=MAX_MARKERS)
    scale: Scale | None = Field(None, description="needed when coordinates are in pixels")
    frame_rate_hz: float | None = Field(
        None, gt=0.0, le=1e5, description="[Hz]; inferred from the time column when left out"
    )
    y_axis: Literal["auto", "up", "down"] = Field(
        "auto", description="image y direction; auto: down for DeepLabCut, up otherwise"
    )
    likelihood_min: float = Field(0.6, ge=0.0, le=1.0, description="DeepLabCut points below drop")
    max_gap_frames: int = Field(10, ge=0, le=10_000, description="longest gap filled [frames]")
    drive_period_s: float | None = Field(
        None, gt=0.0, le=1e3, description="[s]; estimated from the head's motion when left out"
    )
    skip_periods: float = Field(0.0, ge=0.0, le=1e4, description="transient left out [periods]")
    substrate: SubstrateRef | None = Field(None, description="for the Froude number only")
    gravity_m_s2: float = Field(9.81, ge=0.01, le=100.0, description="[m/s^2]")
    note: str = Field("", max_length=2000)

    @model_validator(mode="after")
    def _check_markers(self) -> TrackSpec:
        n = self.body.n_links
        names: set[str] = set()
        places: set[str] = set()
        for i, m in enumerate(self.markers):
            if m.link > n:
                raise ValueError(f"markers.{i}.link: {m.link} but the body has {n} links")
            if m.name in names:
                raise ValueError(f"markers.{i}.name: {m.name!r} is listed twice")
            key = marker_key(m.link, m.at)
            if key in places:
                raise ValueError(
                    f"markers.{i}: two markers at the same place ({key}, link {m.link} {m.at})"
                )
            names.add(m.name)
            places.add(key)
        return self


def marker_key(link: int, at: str) -> str:
    """A place on the body as the trajectory table names it: ``c{i}`` the centre of link ``i``,
    ``p{j}`` joint point ``j`` (``p0`` the tail tip, ``p{N}`` the head tip)."""
    if at == "centre":
        return f"c{link}"
    return f"p{link - 1}" if at == "tail_end" else f"p{link}"


def key_arc_length_m(key: str, lengths_m: list[float]) -> float:
    """The arc length from the tail tip of a place ``c{i}`` or ``p{j}`` [m]."""
    index = int(key[1:])
    edges = [0.0]
    for length in lengths_m:
        edges.append(edges[-1] + length)
    if key[0] == "p":
        return edges[index]
    return edges[index - 1] + 0.5 * lengths_m[index - 1]
