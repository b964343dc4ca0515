"""CompiledDAE.simulate (the Python API): the settings a scene would refuse raise, times take units."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow import Model, One, UnitError
from bondflow.elements import SE, C, R
from bondflow.validation import SettingError


def rc(eliminate: bool = False):
    m = Model("rc")
    j = m.add("j", One())
    m.add("src", SE(E="1 V", domain="electrical"))
    m.add("r", R(R="1 kohm"))
    m.add("c", C(C="1 uF"))
    m.connect(m.src.port, j)
    m.connect(j, m.r.port)
    m.connect(j, m.c.port)
    return m.compile(eliminate=eliminate)


@pytest.mark.parametrize("eliminate", [False, True])
@pytest.mark.parametrize("args, options, fragment", [
    ((1e-3,), {"rtol": -1}, "rtol must be positive and finite, got -1"),
    ((1e-3,), {"rtol": 0}, "rtol must be positive and finite, got 0"),
    ((1e-3,), {"atol": -1e-9}, "atol must be positive"),
    ((1e-3,), {"max_step": 0.0}, "max_step must be positive"),
    ((1e-3,), {"max_step": "0 s"}, "max_step must be positive"),
    ((float("inf"),), {}, "t_end must be a finite time"),
    ((float("nan"),), {}, "t_end must be a finite time"),
    (("inf s",), {}, "t_end must be a finite time"),
    ((0.0,), {}, "t_end must be after the start t0 = 0 s"),
    ((1e-3,), {"t_eval": [0.0, 2e-3]}, "t_eval must be ascending and lie within"),
])
def test_a_setting_the_scenes_refuse_raises(eliminate, args, options, fragment):
    with pytest.raises(SettingError, match=fragment) as info:
        rc(eliminate).simulate(*args, **options)
    assert isinstance(info.value, ValueError)


def test_times_take_units():
    dae = rc()
    a = dae.simulate("1 ms", t_eval=["0 ms", "0.5 ms", "1 ms"], max_step="0.1 ms")
    assert a.status == "success"
    np.testing.assert_allclose(a.t, [0.0, 5e-4, 1e-3], rtol=1e-12)
    v = 1.0 - np.exp(-a.t / 1e-3)                                   # tau = R C = 1 ms
    np.testing.assert_allclose(a["c.port.e"], v, atol=1e-5)         # V, at the default rtol 1e-6
    with pytest.raises(UnitError, match="t_end: expected units of s"):
        dae.simulate("1 kg")


def test_an_unknown_option_is_a_type_error():
    with pytest.raises(TypeError, match="unexpected option 'max_stp'"):
        rc().simulate(1e-3, max_stp=1e-4)
