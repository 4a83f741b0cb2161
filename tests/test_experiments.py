"""Experiment protocols (docs/protocols.md): grids, trial keys, seeds and the configuration fingerprint."""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from selfright import presets
from selfright.errors import InputError
from selfright.experiments import protocols as experiments
from selfright.experiments.protocols import DEG
from selfright.models.opening import OMEGA_ASYMMETRIC
from selfright.trials.spec import Variation

M83 = presets.get("robot-83g")
M100 = presets.get("robot-100g")


def test_symmetric_protocol_is_the_study_grid():
    cfg = experiments.get("symmetric", M83)
    cells = cfg.cells()
    assert len(cells) == 35
    assert cfg.trials_per_cell == 3 and cfg.n_trials == 105
    thetas = sorted({round(c.theta_left / DEG, 9) for c in cells})
    omegas = sorted({round(c.omega_left / DEG, 9) for c in cells})
    assert thetas == [40, 45, 50, 55, 60, 65, 70]
    assert omegas == [25, 50, 75, 100, 125]
    assert all(c.theta_left == c.theta_right and c.omega_left == c.omega_right for c in cells)
    assert [c.index for c in cells] == list(range(35))
    # theta_wing outer, omega_wing inner.
    assert cells[1].keys == (("theta_wing", 40 * DEG), ("omega_wing", 50 * DEG))
    assert experiments.get("symmetric", M100).trials_per_cell == 1
    assert experiments.symmetric(M83, trials_per_cell=7).trials_per_cell == 7


def test_asymmetric_protocol_starts_and_stops_both_wings_together():
    cfg = experiments.get("asymmetric", M100)
    cells = cfg.cells()
    assert len(cells) == 100 and cfg.trials_per_cell == 10 and cfg.n_trials == 1000
    assert sorted({round(c.theta_left / DEG, 9) for c in cells}) == list(range(25, 71, 5))
    for c in cells:
        assert max(c.omega_left, c.omega_right) == pytest.approx(125 * DEG, rel=1e-12)
        assert c.theta_left / c.omega_left == pytest.approx(
            c.theta_right / c.omega_right, rel=1e-12
        )
        big = c.omega_left if c.theta_left >= c.theta_right else c.omega_right
        assert big == pytest.approx(OMEGA_ASYMMETRIC, rel=1e-12)


def test_trial_duration_is_the_opening_plus_the_hold():
    cfg = experiments.symmetric(
        M83, theta_wing=[70 * DEG], omega_wing=[25 * DEG], hold=0.75, trials_per_cell=1
    )
    [t] = cfg.trials()
    assert t.spec.duration == pytest.approx(70 / 25 + 0.75, rel=1e-12)
    acfg = experiments.asymmetric(
        M100, theta_left=[25 * DEG], theta_right=[50 * DEG], trials_per_cell=1, hold=1.0
    )
    [a] = acfg.trials()
    assert a.spec.duration == pytest.approx(50 / 125 + 1.0, rel=1e-12)


def test_seed_golden_values():
    # Golden values: SHA-256 of the key string, first 8 bytes little-endian, shifted right by
    # one bit, computed once with hashlib when the derivation was written. Exact (integers).
    k = experiments.trial_key(
        "symmetric", "robot-83g", (("theta_wing", 40 * DEG), ("omega_wing", 25 * DEG)), 0
    )
    assert k == "symmetric/robot-83g/theta_wing=40.000000/omega_wing=25.000000/trial=0"
    assert experiments.trial_seed(k, 0) == 9198060666365506911
    assert experiments.trial_seed(k, 1) == 5087153192533067528
    k = experiments.trial_key(
        "asymmetric", "robot-100g", (("theta_left", 25 * DEG), ("theta_right", 70 * DEG)), 9
    )
    assert experiments.trial_seed(k, 0) == 3628242207155992308
    assert experiments.trial_seed(k, 12345) == 2271787089285490314
    cfg = experiments.get("symmetric", M83)
    assert cfg.trials()[0].seed == 9198060666365506911


def test_seeds_are_stable_across_processes_and_hash_randomisation():
    code = (
        "from selfright import presets; from selfright.experiments import protocols as experiments;"
        "c = experiments.get('asymmetric', presets.get('robot-100g'), root_seed=3);"
        "print(sum(t.seed % 1000003 for t in c.trials()), c.trials()[123].seed)"
    )
    outs = set()
    for hash_seed in ("0", "4242"):
        proc = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            check=True,
            env={"PYTHONHASHSEED": hash_seed, "PATH": ""},
        )
        outs.add(proc.stdout.strip())
    here = experiments.get("asymmetric", M100, root_seed=3).trials()
    assert outs == {f"{sum(t.seed % 1000003 for t in here)} {here[123].seed}"}


def test_seeds_are_distinct_across_keys_and_root_seeds_and_fit_int64():
    seeds = [t.seed for t in experiments.get("asymmetric", M100).trials()]
    seeds += [t.seed for t in experiments.get("symmetric", M83).trials()]
    seeds += [t.seed for t in experiments.get("symmetric", M100).trials()]
    seeds += [t.seed for t in experiments.get("symmetric", M83, root_seed=1).trials()]
    assert len(set(seeds)) == len(seeds) == 1000 + 105 + 35 + 105
    assert all(0 <= s < 2**63 for s in seeds)


def test_a_trials_seed_does_not_depend_on_the_rest_of_the_grid():
    full = {t.key: t.seed for t in experiments.get("symmetric", M83).trials()}
    part = experiments.symmetric(M83, theta_wing=[70 * DEG, 45 * DEG], omega_wing=[75 * DEG])
    assert len(part.trials()) == 6
    for t in part.trials():
        assert full[t.key] == t.seed
        assert t.spec.seed == t.seed


def test_fingerprint_is_stable_and_changes_with_every_input():
    base = experiments.symmetric(M83, theta_wing=[40 * DEG, 60 * DEG], omega_wing=[25 * DEG])
    fp = experiments.fingerprint(experiments.config_document(base))
    again = experiments.symmetric(M83, theta_wing=[40 * DEG, 60 * DEG], omega_wing=[25 * DEG])
    assert experiments.fingerprint(experiments.config_document(again)) == fp
    variants = [
        dataclasses.replace(base, trials_per_cell=2),
        dataclasses.replace(base, root_seed=1),
        dataclasses.replace(base, variation=Variation.none()),
        dataclasses.replace(base, hold=1.0),
        dataclasses.replace(base, theta_wing=(40 * DEG, 65 * DEG)),
        dataclasses.replace(base, omega_wing=(50 * DEG,)),
        dataclasses.replace(base, morphology=M100),
        dataclasses.replace(base, morphology=M83.replace(friction=0.7)),
    ]
    fps = {experiments.fingerprint(experiments.config_document(v)) for v in variants}
    assert fp not in fps and len(fps) == len(variants)
    doc = experiments.config_document(base)
    assert doc["grid_deg"] == {"theta_wing": [40.0, 60.0], "omega_wing": [25.0]}
    assert doc["mujoco_version"] and len(doc["model_hash"]) == 64
    assert doc["code_digest"] == experiments.CODE_DIGEST and len(doc["code_digest"]) == 64


def test_unknown_experiment_and_bad_counts_are_input_errors():
    with pytest.raises(InputError, match="unknown experiment 'flip'"):
        experiments.get("flip", M83)
    with pytest.raises(InputError, match="trials_per_cell must be an integer >= 1"):
        experiments.symmetric(M83, trials_per_cell=0)
    with pytest.raises(InputError, match="root_seed must be an integer >= 0"):
        experiments.asymmetric(M100, root_seed=-1)
    with pytest.raises(InputError, match="hold must be"):
        experiments.symmetric(M83, hold=0.0)
    with pytest.raises(InputError, match=r"theta_wing grid values must be in \(0, 1.309"):
        experiments.symmetric(M83, theta_wing=[80 * DEG])
    with pytest.raises(InputError, match="theta_right grid must not be empty"):
        experiments.asymmetric(M100, theta_right=[])


_bad_value = st.one_of(
    st.just(float("nan")),
    st.just(float("inf")),
    st.just(-1.0),
    st.just(0.0),
    st.floats(min_value=2.0, max_value=1e6),
    st.text(max_size=3),
    st.none(),
    st.booleans(),
)


@settings(max_examples=60, deadline=None)
@given(
    good=st.lists(st.floats(min_value=0.1, max_value=1.3), max_size=4, unique=True),
    bad=_bad_value,
    where=st.integers(min_value=0, max_value=4),
)
def test_malformed_grids_are_refused_with_one_line(good, bad, where):
    values = list(good)
    values.insert(min(where, len(values)), bad)
    with pytest.raises(InputError) as info:
        experiments.check_grid("theta_wing", values, 0.0, 75 * DEG, unit="rad")
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith("theta_wing grid")


@given(
    values=st.lists(
        st.floats(min_value=1e-3, max_value=1.3),
        min_size=1,
        max_size=6,
        unique_by=lambda x: f"{x / DEG:.6f}",
    )
)
def test_valid_grids_are_kept_in_order(values):
    assert experiments.check_grid("omega_wing", values, 0.0, None, unit="rad/s") == tuple(values)


def test_repeated_grid_values_are_refused():
    with pytest.raises(InputError, match="distinct"):
        experiments.check_grid("theta_wing", [40 * DEG, math.radians(40.0)], 0.0, 1.3, unit="rad")


def test_code_digest_sees_code_but_not_docstrings():
    from selfright.experiments.protocols import _code_without_docstrings

    base = 'def f(x):\n    """Double x."""\n    return 2 * x  # twice\n'
    reworded = 'def f(x):\n    """Twice x, in other words."""\n    return 2 * x\n'
    changed = 'def f(x):\n    """Double x."""\n    return 3 * x\n'
    assert _code_without_docstrings(base) == _code_without_docstrings(reworded)
    assert _code_without_docstrings(base) != _code_without_docstrings(changed)


def test_code_digest_covers_the_shape_and_orientation_modules():
    assert {"selfright.geometry.shape", "selfright.geometry.orientation"} <= set(
        experiments.RESULT_MODULES
    )


def test_a_config_json_nested_too_deep_is_an_unreadable_folder_not_a_recursion_error(tmp_path):
    from selfright.errors import InputError
    from selfright.experiments.runners import LocalRunner, run_sweep

    out = tmp_path / "sweep"
    out.mkdir()
    (out / "config.json").write_text("[" * 100_000 + "]" * 100_000)
    config = experiments.symmetric(
        presets.get("robot-83g"), trials_per_cell=1, theta_wing=[0.7], omega_wing=[2.0]
    )
    with pytest.raises(InputError, match="unreadable config.json"):
        run_sweep(config, out, LocalRunner(workers=1))
