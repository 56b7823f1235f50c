"""per-particle quantities of one snapshot from its stored fields: virial pressure, contact
number and rotation rate (what `sheargear render --color` shows)."""

import numpy as np

from sheargear.kernels.arms import update_world
from sheargear.kernels.dynamics import velocity

__all__ = ["contact_numbers", "rotation_rates", "virial_pressure"]


def virial_pressure(contacts, N):
    """(N,) [k_e] each particle's share of the Eq. (24) virial: p_i = -(1/4) sum over the
    contacts c of particle i of s_c . f_c, with s_c = r_j - r_i and f_c the force on i.

    Eq. (24) gives the pressure p = (P_xx + P_yy)/2 with L^2 P_ab = -sum_c s_c,a f_c,b, so
    L^2 p = -(1/2) sum_c s_c . f_c: each contact's share split equally between its two
    particles, sum_i p_i = L^2 p (a pressure times the box's area, positive = compressive).
    contacts: a probe.Contacts (or anything with i, j, separation (M, 2), force (M, 2)).
    """
    w = -0.25 * np.einsum("ck,ck->c", np.asarray(contacts.separation, dtype=np.float64),
                          np.asarray(contacts.force, dtype=np.float64))
    p = np.zeros(N)
    np.add.at(p, np.asarray(contacts.i), w)
    np.add.at(p, np.asarray(contacts.j), w)
    return p


def contact_numbers(contacts, N):
    """(N,) int32 contacts per particle of a contact list, a side-to-side one counted twice
    (Sec. 5.1): sum over particles = 2 (contacts + side-to-side) = N Z."""
    w = 1 + np.asarray(contacts.side, dtype=np.int32)
    z = np.zeros(N, dtype=np.int32)
    np.add.at(z, np.asarray(contacts.i), w)
    np.add.at(z, np.asarray(contacts.j), w)
    return z


def rotation_rates(system, pos, torque, gamma_dot):
    """(N,) [1/t0] Eq. (14): theta_dot_i = -gamma_dot f(theta_i) + tau_i / (rotational drag),
    the step loop's own velocity kernel (dynamics.velocity) applied to the stored torque tau
    (N,) [k_e] at the stored positions pos (N, 3) [D, D, rad] of a system.System."""
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    torque = np.asarray(torque, dtype=np.float64)
    N, A = system.body.shape[:2]
    world, trig = np.zeros((N, A, 4)), np.zeros((N, 4))
    update_world(pos, system.body, system.n_arms, world, trig)   # cos, sin theta as the kernels
    g, L = float(gamma_dot), float(system.L)
    out = np.empty(N)
    for i in range(N):
        out[i] = velocity(np.int64(i), pos, system.pdata, 0.0, 0.0, float(torque[i]), g, L,
                          trig[i, 0], trig[i, 1])[2]
    return out
