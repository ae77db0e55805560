"""Scenarios: round trips, set() with the command line's checks, key-named errors."""

import pytest

import meniscus
from conftest import ROOT, SMALL


def test_every_builtin_loads_and_round_trips_through_toml():
    names = meniscus.Scenario.builtins()
    assert "quickstart" in names and "drop-2d" in names
    for name in names:
        s = meniscus.Scenario.builtin(name)
        assert s.name == name
        again = meniscus.Scenario.from_toml(s.to_toml())
        assert again == s, name


def test_a_file_loads_equal_to_its_builtin():
    f = meniscus.Scenario.load(ROOT / "examples" / "scenarios" / "drop-2d.toml")
    assert f == meniscus.Scenario.builtin("drop-2d")
    assert f.form == "particles"
    assert meniscus.Scenario.builtin("quickstart").form == "invasion"


def test_set_changes_the_key_and_to_dict_shows_it(small):
    small.set("time.steps", 9).set("kinds[0].viscosity", 0.5)
    d = small.to_dict()
    assert d["time"]["steps"] == 9
    assert d["kinds"][0]["viscosity"] == 0.5
    inv = meniscus.Scenario.builtin("quickstart").set("invasion.g", 1e-4)
    assert inv.to_dict()["invasion"]["g"] == 1e-4


def test_a_bad_value_is_named_by_its_key_and_changes_nothing(small):
    before = small.to_toml()
    with pytest.raises(meniscus.ScenarioError) as e:
        small.set("kinds[0].viscosity", -1.0)
    assert e.value.key == "kinds[0].viscosity"
    assert "kinds[0].viscosity" in str(e.value)
    assert e.value.allowed is not None
    assert small.to_toml() == before
    assert isinstance(e.value, ValueError)


def test_a_missing_key_path_is_named(small):
    with pytest.raises(meniscus.ScenarioError) as e:
        small.set("time.nope.deeper", 1)
    assert e.value.key == "time.nope.deeper"
    assert "there is no `time.nope`" in str(e.value)


def test_an_invasion_key_is_checked_as_on_the_command_line():
    s = meniscus.Scenario.builtin("quickstart")
    with pytest.raises(meniscus.ScenarioError) as e:
        s.set("invasion.dt", -1.0)
    assert e.value.key == "invasion.dt"
    assert "must be > 0" in str(e.value)


def test_unknown_keys_in_toml_are_named():
    with pytest.raises(meniscus.ScenarioError) as e:
        meniscus.Scenario.from_toml(SMALL.replace("viscosity = 1.0", "viscosty = 1.0"))
    assert e.value.key is not None and e.value.key.startswith("kinds[0]")
    assert "viscosty" in str(e.value)


def test_unknown_builtin_and_missing_file():
    with pytest.raises(meniscus.ScenarioError, match="not a built-in"):
        meniscus.Scenario.builtin("no-such")
    with pytest.raises(meniscus.ScenarioError, match="no such file"):
        meniscus.Scenario.load("/nonexistent/file.toml")
