"""``aarwake demo --receiver FILE --native``: the traverse through the native (C) loads FMU.

It prints the same table as the pythonfmu loads FMU's demo (the two FMUs agree to the parity
rule, far below the printed digits; not the |diff| column, where round-off shows), names the FMU it flew, and --native without --receiver is
a usage error that says what to add.
"""

from __future__ import annotations

import re

import pytest

from aarwake.cli import main
from aarwake.fmus.native_loads import LOADS_NATIVE_MODEL_IDENTIFIER
from aarwake.fly.master import native_build_possible
from aarwake.shipped import aircraft_path


def _rows(text):
    """The printed table's rows without the |diff| column (printed in %e: round-off shows there)."""
    rows = [line.split() for line in text.splitlines() if re.match(r"^\s*-?\d+\.\d+\s+-?\d", line)]
    return [row[:3] + row[4:] for row in rows]


@pytest.mark.slow
@pytest.mark.skipif(not native_build_possible(), reason="no C compiler for the native loads FMU")
def test_the_native_demo_prints_the_pythonfmu_demos_table(tmp_path, monkeypatch, capsys):
    from fmpy import read_model_description

    monkeypatch.chdir(tmp_path)
    receiver = str(aircraft_path("tornado.toml"))
    texts = {}
    for kind, extra in (("pythonfmu", []), ("native", ["--native"])):
        argv = ["demo", "--receiver", receiver, "--points", "5", "-o", f"{kind}.png", *extra]
        assert main(argv) == 0
        texts[kind] = capsys.readouterr().out
        assert f"({kind} loads FMU through fmpy, 5 steps)" in texts[kind]
    assert len(_rows(texts["native"])) == 5
    assert _rows(texts["native"]) == _rows(texts["pythonfmu"])
    md = read_model_description(str(tmp_path / "build" / f"{LOADS_NATIVE_MODEL_IDENTIFIER}.fmu"))
    assert md.coSimulation.modelIdentifier == LOADS_NATIVE_MODEL_IDENTIFIER


def test_native_without_a_receiver_is_a_usage_error(capsys):
    assert main(["demo", "--native"]) != 0
    assert "--native runs the native loads FMU and needs --receiver FILE" in capsys.readouterr().err
