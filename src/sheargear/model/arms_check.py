"""the rules a custom table of arms must follow: well-formed, no arm inside another, no two
collinear arms sharing a length (each would count contacts twice in Eq. (2))."""

import math
import numbers

import numpy as np

from sheargear.kernels.layout import MAX_ARMS

from .errors import ShapeError

__all__ = ["ARM_TOL", "collinear_union", "on_spine", "validate_arms"]

# Geometric tolerance [D] for "the same point" in the degenerate-arm rule of custom().
ARM_TOL = 1e-9


def on_spine(point, arm) -> bool:
    """Whether point (2,) lies within ARM_TOL of the spine of arm (4,)."""
    p0, p1 = arm[:2], arm[2:]
    d = p1 - p0
    L2 = float(d @ d)
    s = 0.0 if L2 == 0.0 else min(1.0, max(0.0, float((point - p0) @ d) / L2))
    return float(np.hypot(*(p0 + s * d - point))) <= ARM_TOL


def validate_arms(arms) -> tuple:
    """Arms as a tuple of 4-tuples of floats, or ShapeError.

    Rejected besides malformed input: duplicate arms (the same segment, either direction),
    arms whose spine lies on another arm's spine, and collinear arms whose spines share a
    segment longer than ARM_TOL. For equal widths, capsule(a) ⊂ capsule(b) exactly when
    spine(a) ⊂ spine(b) (if an end of a is off b, stepping 1/2 further away from b leaves b's
    capsule), so such an arm adds nothing to the particle, yet the contact sum of Eq. (2) would
    count every contact on it twice. Two collinear arms that share a length are one arm (the
    union of their capsules is the capsule of the merged spine), and Eq. (2) would count every
    contact along the shared length once per arm: four times where two such particles meet
    there. Arms that cross at an angle (the two arms of a cross), are disjoint (a rigid
    cluster) or share only an end point (a staple's corners, two collinear arms end to end)
    are fine; Eq. (2) is the paper's model for those, and counts a contact within reach of a
    shared end point once on each arm.
    """
    if isinstance(arms, np.ndarray):
        arms = arms.tolist()
    if isinstance(arms, (str, bytes)) or not isinstance(arms, (list, tuple)):
        raise ShapeError("arms", arms, "must be a list of [x0, y0, x1, y1] lists")
    if len(arms) == 0:
        raise ShapeError("arms", arms, "must contain at least one arm")
    if len(arms) > MAX_ARMS:
        raise ShapeError("arms", f"<{len(arms)} arms>",
                         f"must contain at most {MAX_ARMS} arms (the neighbour list's arm index)")
    rows = []
    for i, arm in enumerate(arms):
        key = f"arms[{i}]"
        if isinstance(arm, np.ndarray):
            arm = arm.tolist()
        if not isinstance(arm, (list, tuple)) or len(arm) != 4:
            raise ShapeError(key, arm, "must be a list of 4 numbers [x0, y0, x1, y1]")
        for x in arm:
            if isinstance(x, bool) or not isinstance(x, numbers.Real) or not math.isfinite(x):
                raise ShapeError(key, arm, "must be 4 finite real numbers [x0, y0, x1, y1]")
        rows.append(tuple(float(x) for x in arm))
    table = np.array(rows)
    for i, a in enumerate(table):
        for j, b in enumerate(table):
            if i == j:
                continue
            if on_spine(a[:2], b) and on_spine(a[2:], b):
                if j < i and on_spine(b[:2], a) and on_spine(b[2:], a):
                    raise ShapeError(f"arms[{i}]", rows[i], f"must not duplicate arms[{j}]")
                if not (on_spine(b[:2], a) and on_spine(b[2:], a)):
                    raise ShapeError(f"arms[{i}]", rows[i],
                                     f"must not lie on the spine of arms[{j}] "
                                     "(it would add no area but double its contacts)")
    for i in range(len(table)):
        for j in range(i):
            merged = collinear_union(table[j], table[i])
            if merged is not None:
                arm = ", ".join(f"{x:.12g}" for x in merged)
                raise ShapeError(f"arms[{i}]", rows[i],
                                 f"must not overlap arms[{j}] along one line (together they "
                                 f"are the single arm [{arm}], but would count every contact "
                                 "on their shared length twice); use that arm instead")
    return tuple(rows)


def collinear_union(a, b):
    """The merged spine (x0, y0, x1, y1) of arms a, b (4,) when their spines lie on one line
    (b's end points within ARM_TOL of a's line) and share a segment longer than ARM_TOL; else
    None. The merged spine's end points are the two outermost of the four given ones."""
    p0, d = a[:2], a[2:] - a[:2]
    length = float(np.hypot(*d))
    if length <= ARM_TOL or float(np.hypot(*(b[2:] - b[:2]))) <= ARM_TOL:
        return None   # a disk arm shares no length with anything
    u = d / length
    ends = np.array([a[:2], a[2:], b[:2], b[2:]])
    rel = ends - p0
    if np.abs(rel[2:, 0] * u[1] - rel[2:, 1] * u[0]).max() > ARM_TOL:
        return None
    t = rel @ u                  # positions along a's line: a at 0 and length
    shared = min(length, t[2:].max()) - max(0.0, t[2:].min())
    if shared <= ARM_TOL:
        return None
    return (*ends[t.argmin()], *ends[t.argmax()])
