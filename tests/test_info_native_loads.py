"""``aarwake info`` on the native loads FMU (FMI 2.0 and 3.0): the receiver, the lattice resource
read and checked, the binaries' platform, FMI 3.0's instantiation token; a damaged lattice is said
to be damaged rather than described."""

from __future__ import annotations

import zipfile

import pytest

from aarwake.fly.master import native_build_possible
from aarwake.fmus.cbuild import platform_folder
from aarwake.inspect import describe_fmu
from aarwake.lattice import load_aircraft
from aarwake.shipped import aircraft_path

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not native_build_possible(), reason="no C compiler for the native loads FMU"),
]


def line(lines, key):
    found = [text for text in lines if text.startswith(f"{key:12s}")]
    assert len(found) == 1, (key, lines[:12])
    return found[0]


@pytest.mark.parametrize("fmi_version", [2, 3])
def test_info_describes_the_native_loads_fmu(fmi_version, native_loads_fmu, tmp_path):
    from fmpy import read_model_description

    receiver = aircraft_path("tornado.toml")
    fmu = native_loads_fmu("tornado", fmi_version)  # receiver in default_table_path(), shared
    lines = describe_fmu(fmu)
    assert f"FMI {fmi_version}.0" in line(lines, "model")
    assert line(lines, "validation").endswith("no problems")
    assert f"({receiver.name}, " in line(lines, "receiver")
    assert line(lines, "binaries") == f"{'binaries':12s}{platform_folder(fmi_version)}"
    ac = load_aircraft(receiver)
    lattice = line(lines, "lattice")
    assert "CRC-32 checked" in lattice and f"S_ref {ac.S_ref_m2:g} m^2" in lattice
    assert "resources/wake_table.awt" in line(lines, "table")
    if fmi_version == 3:
        token = read_model_description(str(fmu)).guid
        assert line(lines, "fmi 3.0").startswith(f"fmi 3.0     instantiationToken {token}; ")
    else:
        assert not [text for text in lines if text.startswith("fmi 3.0")]

    damaged = tmp_path / "damaged.fmu"
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(damaged, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "resources/receiver_lattice.awl":
                data = data[:200] + bytes([data[200] ^ 0xFF]) + data[201:]
            dst.writestr(item, data)
    assert "damaged" in line(describe_fmu(damaged), "lattice")
