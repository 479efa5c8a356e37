"""`undulate characterize` tests: every floating-point error raises."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.fixture(autouse=True)
def _strict_floats():
    with np.errstate(all="raise"):
        yield
