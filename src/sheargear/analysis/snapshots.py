"""snapshot inputs of the analyses, normalised once: frames, contact records, the director.

    frames:   a sequence of (pos, box_strain), pos (N, 3) [D, D, rad] = x, y, theta, in the
              Lees-Edwards box of side L whose image above is displaced by +box_strain L in x;
    contacts: per frame, a record with i (M,), j (M,), separation (M, 2) [D] = r_j - r_i
              (minimum image), side (M,) bool (a ``probe.Contacts``, or a tuple
              (i, j, separation[, side])); :func:`frame_contacts` builds one from a frame.
"""

import numpy as np

from .order import ensemble_order

__all__ = ["FOURFOLD_C", "contact_arrays", "director", "frame_arrays", "frame_contacts",
           "positive_number"]

# shapes with C = dI/I below this are 4-fold (beta = 1 cross, disk): their director is theta_4
FOURFOLD_C = 1e-9


# ----------------------------------------------------------------------------------------------
# input normalisation (once, at the boundary)
# ----------------------------------------------------------------------------------------------

def positive_number(name, value):
    """float(value), or ValueError naming `name` unless it is finite and > 0."""
    v = float(value)
    if not np.isfinite(v) or v <= 0.0:
        raise ValueError(f"{name} = {value!r}: must be a finite number > 0")
    return v


def frame_arrays(frames):
    """(F, N, 3) positions and (F,) box strains from a sequence of (pos, box_strain)."""
    frames = list(frames)
    if not frames:
        raise ValueError("frames: need at least one (pos, box_strain) frame, got none")
    pos, strain = [], []
    for f, item in enumerate(frames):
        try:
            p, g = item
        except (TypeError, ValueError):
            raise ValueError(f"frames[{f}]: must be a pair (pos, box_strain), got {type(item)}")
        p = np.asarray(p, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3 or p.shape[0] < 2:
            raise ValueError(f"frames[{f}]: pos must have shape (N, 3) with N >= 2, got {p.shape}")
        if pos and p.shape != pos[0].shape:
            raise ValueError(f"frames[{f}]: pos has shape {p.shape}, frame 0 has {pos[0].shape}; "
                             "all frames must hold the same N")
        if not np.all(np.isfinite(p)):
            raise ValueError(f"frames[{f}]: pos has non-finite entries")
        g = float(g)
        if not np.isfinite(g):
            raise ValueError(f"frames[{f}]: box_strain = {g!r} must be finite")
        pos.append(p)
        strain.append(g)
    return np.ascontiguousarray(pos), np.array(strain)


def contact_arrays(record, f, need_side):
    """(i, j, separation, side) arrays of frame f's contact record; ValueError if malformed,
    or without side flags when need_side."""
    if hasattr(record, "separation"):
        i, j, sep = record.i, record.j, record.separation
        side = getattr(record, "side", None)
    else:
        try:
            i, j, sep, *rest = record
        except (TypeError, ValueError):
            raise ValueError(f"frames_contacts[{f}]: must be a Contacts record or a tuple "
                             f"(i, j, separation[, side]), got {type(record)}")
        side = rest[0] if rest else None
    i = np.asarray(i, dtype=np.int64).ravel()
    j = np.asarray(j, dtype=np.int64).ravel()
    sep = np.asarray(sep, dtype=np.float64).reshape(-1, 2)
    if not len(i) == len(j) == len(sep):
        raise ValueError(f"frames_contacts[{f}]: i, j, separation have lengths "
                         f"{len(i)}, {len(j)}, {len(sep)}; they must agree")
    if side is None:
        if need_side:
            raise ValueError(f"frames_contacts[{f}]: weight='contacts' needs the side-to-side "
                             "flags (a Contacts record, or a tuple with side)")
        side = np.zeros(len(i), dtype=bool)
    side = np.asarray(side, dtype=bool).ravel()
    if len(side) != len(i):
        raise ValueError(f"frames_contacts[{f}]: side has length {len(side)}, i has {len(i)}")
    return i, j, sep, side

# ----------------------------------------------------------------------------------------------
# helpers
# ----------------------------------------------------------------------------------------------

def frame_contacts(system, pos, box_strain):
    """Every contacting arm pair of one snapshot, as a ``probe.Contacts`` record.

    Parameters
    ----------
    system : System
    pos : (N, 3) array_like [D, D, rad]
    box_strain : float
        Lees-Edwards box strain of the frame (only its value mod 1 matters).
    """
    # the kernels only for this helper
    from sheargear.model.probe import contacts_at
    return contacts_at(system, pos, box_strain)


def director(thetas, C):
    """The run's director: (m, theta_m) with m = 2, or m = 4 for 4-fold shapes (C < 1e-9).

    Eqs. (18)-(19) over the ensemble; Sec. 5.4 takes x' along S_2, or along S_4 for the
    beta = 1 cross (C = 0).

    Parameters
    ----------
    thetas : (F, N) array_like [rad]
    C : float
        The shape's anisotropy dI/I (``shape.C``).

    Returns
    -------
    m : int
    theta_m : float [rad], in (-pi/m, pi/m]
    """
    m = 4 if C < FOURFOLD_C else 2
    return m, float(ensemble_order(np.asarray(thetas, dtype=np.float64), m)[1])

