"""One definition per thing: the field tables drive the settings, the CLI, the config check and
the dataset attrs; planning stays light (no Numba, no matplotlib)."""

import subprocess
import sys

import pytest
from conftest import ROOT

from bearstudy import params as P
from bearstudy.settings import METHODS, SOLVER_FIELDS, SolverSettings


def test_method_list_is_the_integrators():
    from bearstudy import integrators

    assert METHODS == integrators.METHODS == SOLVER_FIELDS["method"].choices


def test_every_solver_default_is_in_its_own_range():
    for name, spec in SOLVER_FIELDS.items():
        assert spec.check(name, spec.default) == spec.default, name
    assert SolverSettings().n_samples == 16000  # the defaults together make a valid run


def test_planning_and_help_load_neither_numba_nor_matplotlib():
    config = str(ROOT / "config.yaml")
    code = (f"import sys, yaml, bearstudy.plans as p; p.plan(yaml.safe_load(open({config!r})));"
            "from bearstudy.cli import build_parser; build_parser().format_help();"
            "print(sorted(m for m in ('numba', 'matplotlib', 'scipy.integrate', 'bearstudy.kernels',"
            " 'xarray') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_a_new_field_appears_everywhere_by_itself(monkeypatch):
    """One line in params.FIELDS: the CLI option, the config check and the dataset attrs follow
    without any other change."""
    from bearstudy.cli import build_parser
    from bearstudy.plans import ConfigError, plan
    from bearstudy.simulate import simulate

    monkeypatch.setitem(P.FIELDS, "dummy_gap", P.Field("m", "a dummy gap", lo=0.0, default=1e-6))
    dummy = P._make_params()  # Params is generated from FIELDS at import: regenerate it
    monkeypatch.setattr(P, "Params", dummy)
    # the CLI
    sim = build_parser()._subparsers._group_actions[0].choices["simulate"]
    action = {a.dest: a for a in sim._actions}["dummy_gap"]
    assert action.option_strings == ["--dummy-gap"] and action.help == "a dummy gap [m] (default 1e-06)"
    # the config check of the workflow
    config = {"studies": {"validation": {}, "gravity": {"grid": {"gravity": [1.0]}},
                          "load_speed": {"grid": {"load": [20], "speed": [3000]}},
                          "mass_out": {"grid": {"m_out": [5]}}, "mass_in": {"grid": {"m_in": [5]}}},
              "variants": ["consistent"]}
    bad = r"^params\.dummy_gap = -1 is invalid: allowed is a finite number > 0$"
    with pytest.raises(ConfigError, match=bad):
        plan({**config, "params": {"dummy_gap": -1}})
    with pytest.raises(ConfigError, match=r"did you mean 'dummy_gap'"):
        plan({**config, "params": {"dummy_gab": 1e-6}})
    cases = plan({**config, "params": {"dummy_gap": 2e-6}})["validation"].cases
    assert next(iter(cases.values())).params["dummy_gap"] == 2e-6
    # the dataset attrs
    ds = simulate(dummy(dummy_gap=3e-6), SolverSettings(duration=0.003, settle=0.001))
    assert ds.attrs["param_dummy_gap"] == 3e-6
