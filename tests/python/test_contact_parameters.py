"""HystereticAdhesiveMat from Python: paper defaults, validation messages, the parameter table,
pickling, and the Ip2 mixing (docs/PHYSICS.md §0.2)."""
import copy
import math
import os
import pickle
import sys

import pytest

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, REPO)
import yade_ext as ye  # noqa: E402

# docs/PHYSICS.md §0.2 (paper values [S], units corrected for the viscosities, φf our default)
PAPER = {
    "density": 2000.0,
    "loading_stiffness": 100.0,
    "unloading_stiffness_max": 500.0,
    "adhesion_stiffness": 0.0,
    "plasticity_depth": 0.05,
    "tangential_stiffness": 20.0,
    "static_friction": 0.01,
    "dynamic_friction": 0.01,
    "normal_viscosity": 2e-3,
    "tangential_viscosity": 5e-4,
    "rolling_stiffness": 0.0,
    "rolling_friction": 0.0,
    "rolling_viscosity": 0.0,
    "torsion_stiffness": 0.0,
    "torsion_friction": 0.0,
    "torsion_viscosity": 0.0,
    "noncontact_adhesion": 0.0,  # the non-contact part (docs/PHYSICS.md §2.11), off
    "noncontact_range": 0.0,
}
UNITS = {"density": "kg/m^3", "plasticity_depth": "1", "noncontact_adhesion": "N/m", "noncontact_range": "m"}
for _name in PAPER:
    for _word, _unit in (("stiffness", "N/m"), ("viscosity", "kg/s"), ("friction", "1")):
        if _word in _name:
            UNITS[_name] = _unit


def test_defaults_are_the_paper_values():
    mat = ye.HystereticAdhesiveMat()
    for name, value in PAPER.items():
        assert getattr(mat, name) == value, name
    assert mat.coulomb_reference == "shifted"
    assert not mat.rolling_enabled and not mat.torsion_enabled
    assert mat.values() == dict(PAPER, coulomb_reference="shifted")


def test_parameter_table_declares_every_parameter_once():
    table = ye.HystereticAdhesiveMat.parameters()
    names = [p["name"] for p in table]
    assert sorted(names) == sorted(PAPER) and len(set(names)) == len(names)
    for p in table:
        assert p["default"] == PAPER[p["name"]]
        assert p["unit"] == UNITS[p["name"]], p["name"]
        assert p["symbol"] and len(p["doc"]) > 10 and p["range"]
        assert p["name"] in ye.HystereticAdhesiveMat.__doc__
        assert p["unit"] in getattr(ye.HystereticAdhesiveMat, p["name"]).__doc__
    phi = next(p for p in table if p["name"] == "plasticity_depth")
    assert (phi["range"], phi["low"], phi["high"], phi["low_open"], phi["high_open"]) == (
        "in (0, 1]",
        0.0,
        1.0,
        True,
        False,
    )


def test_readme_parameter_table_matches_the_code():
    """The law's page lists every parameter with the unit, range and default of the spec table."""
    readme = os.path.join(REPO, "yade_ext", "contact", "hysteretic_adhesive", "README.md")
    rows = {}
    with open(readme, encoding="utf-8") as fh:
        for line in fh:
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if len(cells) == 6 and cells[0].startswith("`") and cells[3].startswith("`"):
                rows[cells[0].strip("`")] = cells
    table = ye.HystereticAdhesiveMat.parameters()
    assert sorted(rows) == sorted(p["name"] for p in table)
    for p in table:
        _, _, unit, allowed, default, _ = rows[p["name"]]
        assert (unit, allowed.strip("`"), float(default)) == (p["unit"], p["range"], p["default"])


# Each constraint of the material broken once: (parameter, value, rule in the message).
BROKEN = [
    ("loading_stiffness", 600.0, "must be <= unloading_stiffness_max"),  # k1 > kp
    ("adhesion_stiffness", -1.0, "must be >= 0"),  # kc < 0
    ("plasticity_depth", 0.0, "must be in (0, 1]"),
    ("plasticity_depth", 1.5, "must be in (0, 1]"),
    ("loading_stiffness", 0.0, "must be > 0"),
    ("unloading_stiffness_max", -5.0, "must be > 0"),
    ("tangential_stiffness", 0.0, "must be > 0"),
    ("rolling_stiffness", -1.0, "must be >= 0"),
    ("torsion_stiffness", -1.0, "must be >= 0"),
    ("normal_viscosity", -1e-3, "must be >= 0"),
    ("tangential_viscosity", -1.0, "must be >= 0"),
    ("rolling_viscosity", -1.0, "must be >= 0"),
    ("torsion_viscosity", -1.0, "must be >= 0"),
    ("static_friction", -0.1, "must be >= 0"),
    ("dynamic_friction", -0.1, "must be >= 0"),
    ("rolling_friction", -0.1, "must be >= 0"),
    ("torsion_friction", -0.1, "must be >= 0"),
    ("density", 0.0, "must be > 0"),
    ("density", -2000.0, "must be > 0"),
    ("density", math.nan, "must be > 0"),
    ("adhesion_stiffness", math.inf, "must be >= 0"),
]


@pytest.mark.parametrize("name,value,rule", BROKEN, ids=[f"{n}={v}" for n, v, _ in BROKEN])
def test_constructor_names_parameter_value_and_range(name, value, rule):
    with pytest.raises(ye.ParameterError) as err:
        ye.HystereticAdhesiveMat(**{name: value})
    msg = str(err.value)
    assert msg.startswith(f"HystereticAdhesiveMat.{name} = {value:g} is invalid: {rule}"), msg
    assert isinstance(err.value, ValueError)


@pytest.mark.parametrize("name,value,rule", BROKEN, ids=[f"{n}={v}" for n, v, _ in BROKEN])
def test_setter_validates_and_keeps_the_old_value(name, value, rule):
    mat = ye.HystereticAdhesiveMat()
    with pytest.raises(ye.ParameterError, match=rule.replace("(", r"\(").replace("]", r"\]")):
        setattr(mat, name, value)
    assert getattr(mat, name) == PAPER[name]


def test_all_violations_reported_at_once():
    with pytest.raises(ye.ParameterError) as err:
        ye.HystereticAdhesiveMat(density=0, plasticity_depth=2, adhesion_stiffness=-1, normal_viscosity=-1)
    msg = str(err.value)
    for part in ("density = 0", "plasticity_depth = 2", "adhesion_stiffness = -1", "normal_viscosity = -1"):
        assert part in msg, msg
    assert msg.count("is invalid") == 4


def test_boundaries_and_elastic_limit_are_valid():
    mat = ye.HystereticAdhesiveMat(loading_stiffness=500, plasticity_depth=1.0, static_friction=0, normal_viscosity=0)
    assert mat.loading_stiffness == mat.unloading_stiffness_max  # k1 = kp: elastic
    mat.adhesion_stiffness = 200
    assert mat.adhesion_stiffness == 200


def test_wrong_keywords_and_types_are_type_errors():
    with pytest.raises(TypeError, match="unexpected keyword argument 'k1'.*loading_stiffness"):
        ye.HystereticAdhesiveMat(k1=100)
    with pytest.raises(TypeError, match="density must be a number"):
        ye.HystereticAdhesiveMat(density="2000")
    with pytest.raises(TypeError):
        ye.HystereticAdhesiveMat(2000)
    mat = ye.HystereticAdhesiveMat()
    with pytest.raises(TypeError):
        mat.density = "heavy"


def test_coulomb_reference_switch():
    mat = ye.HystereticAdhesiveMat(coulomb_reference="absolute")
    assert mat.coulomb_reference == "absolute"
    mat.coulomb_reference = ye.CoulombReference.shifted
    assert mat.coulomb_reference == "shifted"
    with pytest.raises(ye.ParameterError, match="coulomb_reference = 'mercury' is invalid"):
        mat.coulomb_reference = "mercury"


def test_pickle_copy_and_repr_round_trip():
    mat = ye.HystereticAdhesiveMat(adhesion_stiffness=200, plasticity_depth=0.07, coulomb_reference="absolute")
    for clone in (
        pickle.loads(pickle.dumps(mat)),
        copy.copy(mat),
        copy.deepcopy(mat),
        eval(repr(mat), {"HystereticAdhesiveMat": ye.HystereticAdhesiveMat}),
    ):
        assert clone == mat and clone is not mat
        assert clone.values() == mat.values()
    other = copy.copy(mat)
    other.adhesion_stiffness = 100
    assert other != mat and mat.adhesion_stiffness == 200  # a copy, not a view


def test_ip2_mixing_rules():
    a = ye.HystereticAdhesiveMat(loading_stiffness=100, static_friction=0.2, plasticity_depth=0.05)
    b = ye.HystereticAdhesiveMat(
        loading_stiffness=300,
        unloading_stiffness_max=1500,
        static_friction=0.5,
        plasticity_depth=0.15,
        adhesion_stiffness=200,
    )
    p = ye.ip2(a, b)
    assert p.loading_stiffness == pytest.approx(2 * 100 * 300 / 400)  # 2ab/(a+b)
    assert p.unloading_stiffness_max == pytest.approx(2 * 500 * 1500 / 2000)
    assert p.adhesion_stiffness == 0  # a non-adhesive partner
    assert p.static_friction == 0.2  # the smaller one
    assert p.plasticity_depth == pytest.approx(0.1)  # arithmetic mean
    q = ye.ip2(a, a)
    assert (q.loading_stiffness, q.unloading_stiffness_max, q.plasticity_depth) == (100, 500, 0.05)
    assert q.plastic_flow_overlap(1e-3) == pytest.approx(500 / 400 * 0.05 * 1e-3)
    with pytest.raises(ye.ParameterError, match="coulomb_reference"):
        ye.ip2(a, ye.HystereticAdhesiveMat(coulomb_reference="absolute"))
