"""Forces and contacts of a state that no Simulation holds (a snapshot, a state read back),
on neighbour lists of its own: the same kernels, in the same order, as Simulation.measure and
Simulation.contacts, so the values are theirs bit for bit; and the record of a contact list."""

from dataclasses import dataclass

import numpy as np

from sheargear.kernels import dynamics
from sheargear.kernels.arms import update_world
from sheargear.kernels.contacts import Slots, contact_list
from sheargear.kernels.layout import DEFAULT_SKIN, N_EXT, N_SLOT, P_D, P_R
from sheargear.kernels.neighbours import build, make_lists


@dataclass(frozen=True)
class Contacts:
    """Every contacting arm pair at one state (M = number of contacts).

    i, j: (M,) particles; a, b: (M,) their arms; r: (M,) [D] spine distance;
    point: (M, 2) [D] contact point relative to r_i; normal: (M, 2) unit, into i;
    force: (M, 2) [k_e/D] on i; separation: (M, 2) [D] r_j - r_i (minimum image);
    side: (M,) bool, side-to-side (Section 5.1).
    """

    i: np.ndarray
    j: np.ndarray
    a: np.ndarray
    b: np.ndarray
    r: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    force: np.ndarray
    separation: np.ndarray
    side: np.ndarray

    def __len__(self):
        return len(self.i)



def contacts_record(ints, flts, side):
    """A Contacts record from contact_list's arrays."""
    return Contacts(ints[:, 0], ints[:, 1], ints[:, 2], ints[:, 3], flts[:, 0], flts[:, 1:3],
                    flts[:, 3:5], flts[:, 5:7], flts[:, 7:9], side)


def _lists_at(system, pos, box_strain):
    """(pos, world, trig, neighbour lists, offset [D]) of a state that no Simulation holds:
    pos (N, 3) [D, D, rad] at Lees-Edwards box strain `box_strain` (only its value mod 1
    matters), with lists of its own (the default skin), never a Simulation's buffers."""
    g = float(box_strain)
    g -= np.floor(g + 0.5)
    pos = np.ascontiguousarray(pos, dtype=np.float64)
    N, A = system.body.shape[:2]
    world, trig = np.zeros((N, A, 4)), np.zeros((N, 4))
    update_world(pos, system.body, system.n_arms, world, trig)
    skin = min(DEFAULT_SKIN, 0.999 * (0.5 * system.L - 2.0 * system.R_max))
    D, R = system.pdata[:, P_D].copy(), system.pdata[:, P_R].copy()
    capacity, arm_capacity = max(16, 4 * N), max(16, 8 * N)
    while True:
        lists = make_lists(N, capacity, arm_capacity)
        pairs, arm_pairs, fits = build(pos, world, system.body, system.n_arms, D, R, skin,
                                       system.L, g * system.L, lists)
        if fits:
            return pos, world, trig, lists, g * system.L
        capacity, arm_capacity = int(1.5 * pairs) + 16, int(1.5 * arm_pairs) + 16


def contacts_at(system, pos, box_strain):
    """Every contacting arm pair of a state that no Simulation holds (a snapshot): pos (N, 3)
    [D, D, rad] in the box of `system` at Lees-Edwards box strain `box_strain` (only its value
    mod 1 matters). The same record, in the same order, as Simulation.contacts at that state."""
    pos, world, _, lists, offset = _lists_at(system, pos, box_strain)
    return contacts_record(*contact_list(pos, world, system.pdata, system.n_arms,
                                   lists.nbr_start, lists.nbr_j, system.L, offset))


def forces_at(system, pos, box_strain, gamma_dot):
    """(forces (N, 3) [k_e/D, k_e] F_x, F_y, tau; theta_dot (N,) [1/t0], Eq. (14) at
    gamma_dot [1/t0]) of a state that no Simulation holds (as contacts_at): the kernel of
    Simulation.measure, whose sums run in the canonical order of the neighbour list, so the
    values are Simulation.forces() at that state bit for bit, whatever the lists' skin."""
    pos, world, trig, lists, offset = _lists_at(system, pos, box_strain)
    cap = lists.nbr_j.shape[0]
    slots = Slots(np.zeros((cap, N_SLOT)), np.zeros((cap, N_EXT)))
    forces, theta_dot = np.empty((system.N, 3)), np.empty(system.N)
    dynamics.measure(pos, world, system.pdata, lists, slots, system.L, float(gamma_dot), offset,
                     forces, theta_dot, trig)
    return forces, theta_dot
