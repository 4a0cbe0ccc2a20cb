"""What a step keeps along a trajectory is what it would compute afresh, at every pose.

The region rule's answer (trust_rule.KeptCause) and the sheet's nearest segment (Station.sheet_distance).

KeptCause answers without computing a distance while the CG cannot have left its region (the distances are
1-Lipschitz in the CG's position and move with the landmarks' speed in x); these paths cross every region's
boundary many times, so a bound that is too generous, a kept answer of the wrong kind or a missed change of
station pair, receiver span or grid shows as a flag that differs from untrusted_cause's.
"""

import numpy as np
import pytest

from aarwake.runtime.landmark_distances import PointDistances, distances_point, sheet_distance, station_at
from aarwake.runtime.table import load_table
from aarwake.runtime.trust_regions import RULE
from aarwake.runtime.trust_rule import KeptCause, untrusted_cause
from aarwake.runtime.variables import PARITY_RELATIVE
from aarwake.shipped import default_table_path
from aarwake.tanker.landmarks import table_landmarks


@pytest.fixture(scope="module")
def shipped_lm():
    return table_landmarks(load_table(default_table_path()))


def _traverses(lm, n):
    """Lateral traverses at fixed x through the tips, the kink and the sheet (the benchmark's kind of path)."""
    b = lm.span_m
    y = np.linspace(-0.7 * b, 0.7 * b, n)
    for x_spans, z in ((1.0, 0.3), (2.0, 1.0), (3.0, -0.5)):
        yield [(-x_spans * b, v, z + 0.02 * np.sin(v)) for v in y.tolist()]


def _wander(lm, n, seed):
    """A random walk: centimetres per step in y and z, millimetres in x, over several station pairs."""
    rng = np.random.default_rng(seed)
    b = lm.span_m
    steps = rng.normal(size=(n, 3)) * (0.003, 0.05, 0.05)
    start = np.array((-1.5 * b, -0.55 * b, 0.5))
    return [tuple(p) for p in (start + np.cumsum(steps, axis=0)).tolist()]


def _run(lm, path, b_receiver_m=13.91, in_table=None):
    """(flags from KeptCause, flags from untrusted_cause, how many poses KeptCause answered unevaluated)."""
    kept, station, got, want, unevaluated = KeptCause(), None, [], [], 0
    for k, (x, y, z) in enumerate(path):
        inside = True if in_table is None else in_table[k]
        station = station_at(lm, x, station)
        dist = PointDistances(lm, x, y, z, station)
        got.append(kept.cause(RULE, lm, station, y, z, b_receiver_m, inside, dist) is None)
        unevaluated += dist._d == [None] * 4
        want.append(untrusted_cause(RULE, lm, x, distances_point(lm, x, y, z), b_receiver_m, inside) is None)
    return got, want, unevaluated


def test_the_kept_answer_is_the_rule_s_on_lateral_traverses(shipped_lm):
    for path in _traverses(shipped_lm, 4000):
        got, want, unevaluated = _run(shipped_lm, path)
        assert got == want
        assert sum(a != b for a, b in zip(want, want[1:])) >= 2  # the path crosses regions
        assert unevaluated > len(path) // 2  # and the kept answers are most


def test_the_kept_answer_is_the_rule_s_on_a_random_walk_across_stations(shipped_lm):
    path = _wander(shipped_lm, 20000, 3)
    got, want, unevaluated = _run(shipped_lm, path)
    assert got == want
    assert sum(a != b for a, b in zip(want, want[1:])) >= 2
    assert unevaluated > 0


def test_the_kept_answer_follows_the_landmarks_as_x_changes(shipped_lm):
    # y and z held beside the tip's region while x sweeps back and forth over many station pairs: the
    # flag changes because the tip vortex and the region's size move with x
    b = shipped_lm.span_m
    s = np.linspace(0.0, 1.0, 4000)
    x = (-b * (2.0 + 0.9 * np.sin(6.0 * np.pi * s))).tolist()
    for y in (35.3, 36.0):
        got, want, unevaluated = _run(shipped_lm, [(v, y, -0.3) for v in x])
        assert got == want
        assert sum(a != b for a, b in zip(want, want[1:])) >= 2
        assert unevaluated > len(x) // 2


def test_a_change_of_span_or_of_the_grid_flag_is_evaluated(shipped_lm):
    path = next(_traverses(shipped_lm, 2000))
    rng = np.random.default_rng(8)
    in_table = (rng.uniform(size=len(path)) > 0.05).tolist()
    got, want, _ = _run(shipped_lm, path, in_table=in_table)
    assert got == want
    for b_receiver_m in (5.0, 20.0, 60.0):  # (60 m: above the measured span ratio, never trusted)
        got, want, _ = _run(shipped_lm, path, b_receiver_m)
        assert got == want
    kept = KeptCause()
    x, y, z = path[len(path) // 2]
    station = station_at(shipped_lm, x)
    for b_receiver_m in (13.91, 40.0, 13.91, 60.0):
        cause = kept.cause(RULE, shipped_lm, station, y, z, b_receiver_m)  # (the distances made when needed)
        assert cause == untrusted_cause(RULE, shipped_lm, x, distances_point(shipped_lm, x, y, z), b_receiver_m)


def _sheet_along(lm, path):
    """(the kept stations' sheet distances, the array rule's, how many the kept nearest segment answered)."""
    station, got, want, searched = None, [], [], 0
    for x, y, z in path:
        station = station_at(lm, x, station)
        before = station._near
        got.append(station.sheet_distance(complex(y, z)))
        searched += station._near is not before
        want.append(sheet_distance(lm.packed_at(x), complex(y, z)))
    return np.array(got), np.array(want), len(path) - searched


def test_the_sheet_distance_kept_along_a_path_is_the_array_rule_s(shipped_lm):
    b = shipped_lm.span_m
    s = np.linspace(0.0, 1.0, 4000)
    # (x sweeping at a fixed y and z: the nearest segment changes because the sheet moves with x)
    sweep = [(v, 0.1 * b, 0.5) for v in (-b * (2.0 + 0.9 * np.sin(6.0 * np.pi * s))).tolist()]
    for path in [*_traverses(shipped_lm, 4000), _wander(shipped_lm, 20000, 4), sweep]:
        got, want, kept = _sheet_along(shipped_lm, path)
        assert np.all(np.abs(got - want) <= np.maximum(4 * np.spacing(want), PARITY_RELATIVE * b))
        assert kept > len(path) // 50  # the kept segment answers (else this would test only the search)
