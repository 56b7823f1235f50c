"""what one sample of a run records: Eqs. (16)-(19) and (24) at the current state.

A sample never changes the state. The names here are the HDF5 time-series datasets (see the
README for units); ensemble quantities (S_m from averaged cos and sin, sigma_d and mu from the
averaged tensor) are formed only in `summary`, after averaging, as the paper does.
"""

from .order import order_moments, order_parameter

# Per-sample columns, in file order.
SAMPLE_FIELDS = (
    "strain",        # total strain gamma
    "pxx", "pxy", "pyx", "pyy",  # Eq. (24) pressure tensor [k_e/D^2]
    "pressure",      # p = (pxx + pyy)/2
    "energy",        # elastic energy per particle [k_e]
    "n_contacts",    # contacting arm pairs
    "n_side",        # of which side-to-side
    "Z",             # contacts per particle, side-to-side counted twice (Sec. 5.1)
    "theta_dot",     # (1/N) sum_i theta_dot_i / gamma_dot, Eq. (16) before the ensemble average
    "cos2", "sin2", "S2", "theta2",  # (1/N) sum cos 2 theta_i, sin ..., and this sample's S_2, theta_2
    "cos4", "sin4", "S4", "theta4",
    "theta_unwrapped",  # (1/N) sum_i of theta_i without wraps [rad]: its change over a stretch
                        # is the mean net rotation, whose rate gives Eq. (16) without the
                        # elastic oscillations of theta_dot (summary: rotation_net)
)


def sample(sim):
    """One row of SAMPLE_FIELDS at the simulation's current state."""
    m = sim.measure()
    N = sim.system.N
    P = m["stress"]
    theta = sim.pos[:, 2]
    gd = sim.gamma_dot
    row = {
        "strain": sim.strain,
        "pxx": P[0, 0], "pxy": P[0, 1], "pyx": P[1, 0], "pyy": P[1, 1],
        "pressure": m["pressure"],
        "energy": m["energy"] / N,
        "n_contacts": float(m["n_contacts"]),
        "n_side": float(m["n_side"]),
        "Z": m["Z"],
        "theta_dot": float(m["theta_dot"].mean() / gd) if gd != 0 else float("nan"),
        "theta_unwrapped": float(sim.theta_unwrapped.mean()),
    }
    for mm in (2, 4):
        c, s = order_moments(theta, mm)
        S, th = order_parameter(c, s, mm)
        row[f"cos{mm}"] = float(c)
        row[f"sin{mm}"] = float(s)
        row[f"S{mm}"] = float(S)
        row[f"theta{mm}"] = float(th)
    return row
