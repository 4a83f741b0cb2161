"""The trial spec layer: the variation model, its TOML form, and the trial spec."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from selfright import presets
from selfright.errors import InputError
from selfright.sim.trial import TrialSpec
from selfright.trials.spec import (
    VARIATION_TOML_KEYS,
    Variation,
    variation_from_toml_dict,
    variation_to_toml_dict,
)

DEG = math.pi / 180.0


def test_the_variation_has_no_defaults_of_its_own():
    # Each preset gives its own magnitudes; none may come from a class default.
    with pytest.raises(TypeError):
        Variation()  # type: ignore[call-arg]
    assert all(f.default is dataclasses.MISSING for f in dataclasses.fields(Variation))


def test_draw_is_uniform_on_the_half_widths():
    # Reference: the draw maps default_rng(seed).uniform(-1, 1, 8) onto the half-widths.
    v = Variation(2 * DEG, 3 * DEG, 5 * DEG, 0.1, 0.02, 0.05, 0.0)
    u = np.random.default_rng(7).uniform(-1.0, 1.0, size=8)
    s = v.draw(7)
    assert (s.pitch, s.roll, s.yaw) == (2 * DEG * u[0], 3 * DEG * u[1], 5 * DEG * u[2])
    assert s.friction_scale == 1.0 + 0.1 * u[3]
    assert s.delay == (0.02 * 0.5 * (1 + u[4]), 0.02 * 0.5 * (1 + u[5]))
    assert s.speed_scale == (1.0 + 0.05 * u[6], 1.0 + 0.05 * u[7])
    assert Variation.none().draw(7).delay == (0.0, 0.0)


def test_the_toml_form_round_trips_bit_for_bit():
    for name in presets.NAMES:
        v = presets.variation(name)
        table = variation_to_toml_dict(v)
        assert list(table) == list(VARIATION_TOML_KEYS.values())
        assert variation_from_toml_dict(table, Variation.none()) == v
    assert all(k.endswith(("_rad", "_s", "_scale")) for k in VARIATION_TOML_KEYS.values())


def test_a_partial_table_keeps_the_base_values():
    base = presets.ASSUMED_VARIATION
    v = variation_from_toml_dict({"delay_s": 0.03}, base)
    assert v == dataclasses.replace(base, delay=0.03)
    with pytest.raises(InputError, match="unknown key 'delay' in \\[variation\\]"):
        variation_from_toml_dict({"delay": 0.03}, base)
    with pytest.raises(InputError, match="variation yaw must be in"):
        variation_from_toml_dict({"yaw_rad": 4.0}, base)


def test_the_spec_mirrors_and_checks_its_variation():
    v = presets.variation("robot-83g")
    spec = TrialSpec(60 * DEG, 40 * DEG, 2.0, 1.5, 3, v, 1.0)
    assert spec.mirrored() == TrialSpec(40 * DEG, 60 * DEG, 1.5, 2.0, 3, v, 1.0)
    with pytest.raises(InputError, match="variation must be a Variation"):
        TrialSpec(1.0, 1.0, 1.0, 1.0, 0, dataclasses.asdict(v), 1.0)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="theta_left"):
        spec.check_for(presets.get("robot-83g").replace(theta_wing_max=50 * DEG))


def test_the_old_import_path_of_the_trial_types_warns_and_forwards():
    import selfright.trials.spec as old
    from selfright.sim.trial import TrialResult, TrialSpec

    with pytest.warns(DeprecationWarning, match="selfright.sim.trial"):
        assert old.TrialSpec is TrialSpec
    with pytest.warns(DeprecationWarning, match="selfright.sim.trial"):
        assert old.TrialResult is TrialResult
