"""The settings of a simulation, checked once (bondflow.validation) for scenes and the Python API alike."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bondflow.units import UnitError
from bondflow.validation import (MAX_OUTPUT_POINTS, SettingError, SettingUnitError, simulation_settings,
                                 time_value)


@pytest.mark.parametrize("value, seconds", [(2, 2.0), (0.5, 0.5), ("5 ms", 5e-3), ("1 min", 60.0),
                                            (np.float32(0.25), 0.25)])
def test_a_time_is_seconds_or_a_quantity(value, seconds):
    assert time_value(value, "t_end") == pytest.approx(seconds, rel=1e-12)


@pytest.mark.parametrize("value, error, fragment", [
    (math.inf, SettingError, "t_end must be a finite time, got inf"),
    (1e400, SettingError, "t_end must be a finite time"),
    ("inf s", SettingError, "t_end must be a finite time, got 'inf s'"),
    (math.nan, SettingError, "t_end must be a finite time"),
    ("1 kg", SettingUnitError, "t_end: expected units of s"),
    (True, SettingError, "expected a time"),
    ("soon", SettingUnitError, "cannot read 'soon' as a quantity"),
    (None, SettingError, "expected a time"),
])
def test_a_bad_time_names_the_setting(value, error, fragment):
    with pytest.raises(error) as info:
        time_value(value, "t_end")
    assert fragment in str(info.value) and info.value.option == "t_end"
    assert isinstance(info.value, ValueError)


def test_a_time_of_the_wrong_dimension_is_also_a_unit_error():
    with pytest.raises(UnitError):
        simulation_settings("3 V")


@pytest.mark.parametrize("options, option, fragment", [
    ({"rtol": -1}, "rtol", "rtol must be positive and finite, got -1"),
    ({"rtol": 0}, "rtol", "rtol must be positive and finite, got 0"),
    ({"rtol": math.nan}, "rtol", "rtol must be positive and finite"),
    ({"rtol": 1.0}, "rtol", "rtol must be below 1"),
    ({"rtol": 1e-17}, "rtol", "rtol must be at least 2.2e-14"),
    ({"rtol": "1e-6"}, "rtol", "rtol must be a positive number"),
    ({"rtol": True}, "rtol", "rtol must be a positive number"),
    ({"atol": 0.0}, "atol", "atol must be positive and finite, got 0.0 (an absolute tolerance of zero"),
    ({"atol": [1e-8, -1.0, 1e-8]}, "atol", "atol must be positive and finite"),
    ({"atol": [1e-8, 1e-8]}, "atol", "array of shape (3,), one per unknown; got shape (2,)"),
    ({"max_step": 0.0}, "max_step", "max_step must be positive"),
    ({"max_step": "0 s"}, "max_step", "max_step must be positive"),
    ({"max_step": "-1 ms"}, "max_step", "max_step must be positive"),
    ({"max_step": math.nan}, "max_step", "max_step must be a time, or inf for no limit"),
    ({"max_step": "2 m"}, "max_step", "max_step: expected units of s"),
    ({"h0": 0.0}, "h0", "h0 must be positive"),
    ({"h0": math.inf}, "h0", "h0 must be a finite time"),
    ({"max_order": 0}, "max_order", "max_order must be 1 to 5, got 0"),
    ({"max_order": 2.5}, "max_order", "max_order must be an integer"),
    ({"max_steps": 0}, "max_steps", "max_steps must be at least 1"),
    ({"index2": "drop"}, "index2", "index2 must be one of 'exclude', 'scale'"),
    ({"linear_solver": "lu"}, "linear_solver", "linear_solver must be one of 'auto', 'dense', 'sparse'"),
    ({"initialize": 1}, "initialize", "initialize must be one of True, False"),
    ({"t_eval": [0.0, 2.0]}, "t_eval", "t_eval must be ascending and lie within [t0, t_end] = [0, 1] s"),
    ({"t_eval": [0.5, 0.2]}, "t_eval", "t_eval must be ascending"),
    ({"t_eval": [0.0, math.nan]}, "t_eval", "t_eval[1] must be a finite time"),
    ({"t_eval": np.array([0.0, math.inf])}, "t_eval", "every output time must be finite"),
    ({"t_eval": ["1 ms", "1 kg"]}, "t_eval", "t_eval[1]: expected units of s"),
    ({"on_step": 3}, "on_step", "on_step must be a function or None"),
])
def test_a_bad_setting_is_refused_naming_it(options, option, fragment):
    with pytest.raises(SettingError) as info:
        simulation_settings(1.0, n=3, **options)
    assert info.value.option == option
    assert fragment in str(info.value), str(info.value)


def test_good_settings_come_back_converted():
    kw = simulation_settings("10 ms", rtol=1e-8, atol=np.full(2, 1e-10), n=2, max_step="1 ms", h0="1 us",
                             t_eval=["0 ms", "5 ms", 0.01], max_order=3, index2="scale", error_filter="auto")
    assert kw["t_end"] == pytest.approx(0.01, rel=1e-12)
    assert kw["max_step"] == pytest.approx(1e-3, rel=1e-12) and kw["h0"] == pytest.approx(1e-6, rel=1e-12)
    np.testing.assert_allclose(kw["t_eval"], [0.0, 5e-3, 1e-2], rtol=1e-12)
    assert kw["max_order"] == 3 and kw["index2"] == "scale"
    assert simulation_settings(1.0, max_step=math.inf)["max_step"] == math.inf   # no limit


def test_t_end_must_follow_t0():
    with pytest.raises(SettingError, match="t_end must be after the start t0 = 2 s"):
        simulation_settings(1.0, t0=2.0)


def test_an_unknown_option_is_a_type_error_with_a_suggestion():
    with pytest.raises(TypeError, match=r"unexpected option 'rtoll' \(did you mean 'rtol'"):
        simulation_settings(1.0, rtoll=1e-6)


def test_too_many_output_times_are_refused_before_they_are_made():
    with pytest.raises(SettingError, match="at most 10,000,000 output times"):
        simulation_settings(1.0, t_eval=np.zeros(MAX_OUTPUT_POINTS + 1))
