"""The muscle's options are declared once, in C++ (Tsianos2012Muscle::Options and its energetics
options, with each enumerated option's name table): vo2sim.MuscleOptions binds them, the Python
muscle and task take them, and the command line offers the same choices and defaults."""
import argparse

import numpy as np
import pytest

import vo2sim
from vo2sim.cli import build_parser

CHOICES = vo2sim.MuscleOptions.choices


def _muscle_parser(name="isometric"):
    top = build_parser()
    sub = next(a for a in top._actions if isinstance(a, argparse._SubParsersAction)).choices["muscle"]
    return next(a for a in sub._actions if isinstance(a, argparse._SubParsersAction)).choices[name]


@pytest.mark.parametrize("field", sorted(CHOICES))
def test_every_name_of_an_option_builds_a_muscle_that_keeps_it(field):
    # The transcribed set declares no fixed velocity unit, so that every unit may be chosen.
    for name in CHOICES[field]:
        m = vo2sim.Muscle.from_table("VL", energetics="tsianos2012_transcribed", **{field: name})
        assert getattr(m.core.options, field) == name  # what the C++ muscle holds
        task = vo2sim.KneeTask(energetics="tsianos2012_transcribed", **{field: name})
        assert getattr(task._core.muscle(0).options, field) == name


@pytest.mark.parametrize("field", sorted(CHOICES))
def test_a_name_outside_an_options_table_is_refused_naming_the_option_and_its_choices(field):
    with pytest.raises(vo2sim.InvalidParameterError) as e:
        vo2sim.MuscleOptions(**{field: "no_such_choice"})
    text = str(e.value)
    assert f"invalid {field} = no_such_choice" in text
    assert all(name in text for name in CHOICES[field]), text


@pytest.mark.parametrize("bad, named", [({"units_per_fiber_type": 2.5}, "units_per_fiber_type = 2.5"),
                                        ({"units_per_fiber_type": True}, "units_per_fiber_type = True"),
                                        ({"recruitmnet": "lumped"}, "recruitmnet = 'lumped': is not an option")])
def test_a_bad_field_is_refused_by_name(bad, named):
    for build in (vo2sim.MuscleOptions, lambda **kw: vo2sim.Muscle.from_table("VL", **kw),
                  lambda **kw: vo2sim.KneeTask(**kw)):
        with pytest.raises(vo2sim.InvalidParameterError, match=named):
            build(**bad)


def test_the_command_line_offers_the_cores_choices_and_defaults():
    p, defaults = _muscle_parser(), vo2sim.MuscleOptions()
    flags = {"recruitment": "--recruitment", "activation_scaling": "--activation-scaling",
             "lengthening": "--lengthening", "recovery": "--recovery",
             "velocity_normalization": "--velocity-normalization"}
    assert set(flags) == set(CHOICES)
    for field, flag in flags.items():
        action = next(a for a in p._actions if flag in a.option_strings)
        assert list(action.choices) == list(CHOICES[field]), field
        assert action.default == getattr(defaults, field), field
    units = next(a for a in p._actions if "--units-per-type" in a.option_strings)
    assert units.default == defaults.units_per_fiber_type


def test_options_given_whole_or_as_keywords_make_the_same_task_and_reach_the_engine():
    """A task made with a MuscleOptions and one made with its fields as keywords simulate the
    typical set identically; the option is not lost on the way: the activation energy scaled by
    firing rate instead of Af at L0 gives another activation cost."""
    firing = vo2sim.MuscleOptions(activation_scaling="firing_rate")
    a = vo2sim.KneeTask(options=firing).simulate(vo2sim.KneeTask().typical_parameters(), output_interval_s=0.1)
    b = vo2sim.KneeTask(activation_scaling="firing_rate").simulate(vo2sim.KneeTask().typical_parameters(),
                                                                    output_interval_s=0.1)
    default = vo2sim.KneeTask().simulate(vo2sim.KneeTask().typical_parameters(), output_interval_s=0.1)
    assert a.metabolic_rate_W == b.metabolic_rate_W
    assert np.array_equal(a.knee_angle_deg, b.knee_angle_deg)
    assert a.activation_W != pytest.approx(default.activation_W, rel=1e-3)
    # Whole options and keywords on top: the keywords win, the rest is kept.
    both = vo2sim.KneeTask(options=firing, recovery="first_order_lag").options
    assert (both.activation_scaling, both.recovery) == ("firing_rate", "first_order_lag")
