"""Geometry files: bad input is refused with the file and the field named; the lattice layout."""

import numpy as np
import pytest

from aarwake.lattice import GeometryError, build_lattice, load_aircraft

GOOD = """
[aircraft]
name = "t"
S_ref_m2 = 10.0
c_ref_m = 1.0
b_ref_m = 10.0

[[surfaces]]
name = "wing"
kind = "wing"
n_span = 4
n_chord = 2
sections = [ { le_m = [0.0, 0.0, 0.0], chord_m = 1.0 }, { le_m = [0.5, 5.0, 0.5], chord_m = 0.5 } ]
"""


def write(tmp_path, text):
    p = tmp_path / "ac.toml"
    p.write_text(text)
    return p


def test_good_file_builds_a_mirrored_lattice(tmp_path):
    ac = load_aircraft(write(tmp_path, GOOD))
    lat = build_lattice(ac.surfaces)
    assert lat.n == 2 * 4 * 2 and lat.n_strips == 8
    # body axes: x forward (file x aft), z down (file z up); strips run port to starboard
    assert np.all(lat.control_m[:, 0] < 0)
    assert np.all(np.diff(lat.strip_centre_m[:, 1]) > 0)
    assert np.all(lat.normal[:, 2] < 0)  # a wing's normal points up: -z in body axes
    assert lat.strip_width_m.sum() == pytest.approx(2 * np.hypot(5.0, 0.5))


@pytest.mark.parametrize(
    "old,new,field",
    [
        ("S_ref_m2 = 10.0", "S_ref_m2 = -1.0", "S_ref_m2"),
        ("n_span = 4", "n_span = 0", "n_span"),
        ("n_chord = 2", "n_chord = 1.5", "n_chord"),
        ("chord_m = 0.5", "chord_m = 0.0", "chord_m"),
        ('kind = "wing"', 'kind = "canard"', "kind"),
        ("b_ref_m = 10.0\n", "\n", "b_ref_m"),
        ("le_m = [0.5, 5.0, 0.5]", "le_m = [0.5, 5.0]", "le_m"),
        ("le_m = [0.5, 5.0, 0.5]", "le_m = [0.5, 0.0, 0.0]", "same span-wise station"),
    ],
)
def test_bad_field_is_named_with_the_file(tmp_path, old, new, field):
    path = write(tmp_path, GOOD.replace(old, new))
    with pytest.raises(GeometryError) as err:
        load_aircraft(path)
    assert field in str(err.value) and str(path) in str(err.value)


def test_missing_file_and_bad_toml_say_so(tmp_path):
    with pytest.raises(GeometryError, match="no such file"):
        load_aircraft(tmp_path / "nope.toml")
    with pytest.raises(GeometryError, match="not valid TOML"):
        load_aircraft(write(tmp_path, "[aircraft\nname="))
