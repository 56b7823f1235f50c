"""segment_closest against plane-geometry references, degenerate branches included."""

import numpy as np
import pytest
from reference import dense_segment_distance, segment_distance

from sheargear.kernels import geometry as g


def closest(p0, p1, q0, q1):
    p0, p1, q0, q1 = map(np.asarray, (p0, p1, q0, q1))
    d1, d2 = p1 - p0, q1 - q0
    s, t, br = g.segment_closest(p0[0], p0[1], d1[0], d1[1], q0[0], q0[1], d2[0], d2[1])
    return p0 + s * d1, q0 + t * d2, br


def test_random_segments_match_reference():
    rng = np.random.default_rng(0)
    for _ in range(2000):
        p0, p1, q0, q1 = rng.uniform(-2, 2, (4, 2))
        pi, qj, _ = closest(p0, p1, q0, q1)
        assert np.linalg.norm(pi - qj) == pytest.approx(segment_distance(p0, p1, q0, q1), abs=1e-12)


@pytest.mark.parametrize("case,expected,branch", [
    # exactly parallel, stacked: overlap [1, 3] of P, middle at x = 2
    (([0, 0], [3, 0], [1, 1], [4, 1]), 1.0, g.BRANCH_PARALLEL),
    # antiparallel, stacked
    (([0, 0], [3, 0], [4, 0.5], [1, 0.5]), 0.5, g.BRANCH_PARALLEL),
    # collinear, overlapping (distance 0)
    (([0, 0], [2, 0], [1, 0], [3, 0]), 0.0, g.BRANCH_PARALLEL),
    # collinear, end to end with a gap
    (([0, 0], [1, 0], [1.5, 0], [3, 0]), 0.5, g.BRANCH_PARALLEL_APART),
    # parallel, not facing
    (([0, 0], [1, 0], [2, 1], [3, 1]), np.hypot(1, 1), g.BRANCH_PARALLEL_APART),
    # perpendicular, T
    (([0, 0], [2, 0], [1, 0.3], [1, 2]), 0.3, g.BRANCH_GENERIC),
    # crossing
    (([0, 0], [2, 0], [1, -1], [1, 1]), 0.0, g.BRANCH_GENERIC),
    # point-like against a segment and against a point
    (([1, 1], [1, 1], [0, 0], [2, 0]), 1.0, g.BRANCH_POINT_SEGMENT),
    (([0, 0], [2, 0], [3, 0], [3, 0]), 1.0, g.BRANCH_POINT_SEGMENT),
    (([0, 0], [0, 0], [0.6, 0.8], [0.6, 0.8]), 1.0, g.BRANCH_POINTS),
])
def test_degenerate_cases(case, expected, branch):
    pi, qj, br = closest(*case)
    assert br == branch
    assert np.all(np.isfinite(pi)) and np.all(np.isfinite(qj))
    assert np.linalg.norm(pi - qj) == pytest.approx(expected, abs=1e-12)
    assert np.linalg.norm(pi - qj) == pytest.approx(
        dense_segment_distance(*map(np.asarray, case)), abs=2e-3)


def test_parallel_overlap_picks_middle_symmetrically():
    P = (np.array([0.0, 0.0]), np.array([3.0, 0.0]))
    Q = (np.array([1.0, 0.7]), np.array([4.0, 0.7]))
    pi, qj, _ = closest(*P, *Q)
    assert pi == pytest.approx([2.0, 0.0]) and qj == pytest.approx([2.0, 0.7])
    # exchanging the roles of the two spines gives the same contact
    qj2, pi2, _ = closest(*Q, *P)
    assert pi2 == pytest.approx(pi) and qj2 == pytest.approx(qj)


@pytest.mark.parametrize("eps", [1e-3, 1e-6, 1e-8, 1e-10, 1e-13, -1e-13, -1e-10, -1e-6])
def test_nearly_parallel_is_continuous_with_reference(eps):
    # tiny tilts on either side of exact parallel: the distance error is bounded by the
    # geometry.PARALLEL_SIN2 trade-off, ~ spine length x sin(angle) and never above 1e-8
    case = ([0, 0], [3, 0], [1, 1], [4, 1 + eps])
    pi, qj, _ = closest(*case)
    err = abs(np.linalg.norm(pi - qj) - segment_distance(*map(np.asarray, case)))
    assert err <= min(abs(eps), 1e-8) + 1e-14
