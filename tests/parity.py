"""Test helpers for the parity rule between two implementations (the C FMU and the Python one).

Numbers: :func:`assert_outputs_agree` applies :func:`aarwake.runtime.variables.parity_report`
(max(4 ulp, 1e-12 x the output's declared scale)). Messages: :func:`same_facts` holds two log
messages to the same facts (the same words and names, the same numbers to 6 significant
figures), not to the same bytes.
"""

from __future__ import annotations

import math
import re

from aarwake.runtime import variables as declared

#: a number as C's %g or Python's repr writes it, or nan / inf
_NUMBER = re.compile(r"(?<![\w.])[-+]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|nan|inf)(?![\w])")


def facts(message: str):
    """(the words with every number replaced by '#', the numbers) of a log message."""
    numbers = [float(m) for m in _NUMBER.findall(message)]
    words = " ".join(_NUMBER.sub("#", message).split())
    return words, numbers


def same_facts(a: str, b: str, rel=5e-6) -> bool:
    """Do messages a and b state the same facts: equal words, numbers equal to 6 significant figures
    (a number printed with 6 is within half a unit of its 6th digit, 5e-6 of itself)?"""
    (wa, na), (wb, nb) = facts(a), facts(b)
    if wa != wb or len(na) != len(nb):
        return False
    for x, y in zip(na, nb):
        if math.isnan(x) or math.isnan(y):
            if not (math.isnan(x) and math.isnan(y)):
                return False
        elif x != y and abs(x - y) > rel * max(abs(x), abs(y)) * 1.0000001:
            return False
    return True


def assert_same_facts(ours, theirs):
    """Two lists of messages, pairwise the same facts."""
    assert len(ours) == len(theirs), (len(ours), len(theirs))
    for a, b in zip(ours, theirs):
        assert same_facts(a, b), (a, b)


def assert_outputs_agree(variables, got, ref, V_mps, span_m, qS_N=None, b_ref_m=None):
    """Every output of ``variables`` within the parity rule; returns each one's largest difference / scale
    (qS_N and b_ref_m: the receiver's, for the loads)."""
    report = declared.parity_report(variables, got, ref, V_mps, span_m, qS_N, b_ref_m)
    beyond = {name: r for name, r in report.items() if not r[1] <= 1.0}
    assert not beyond, beyond
    return {name: r[0] for name, r in report.items()}
