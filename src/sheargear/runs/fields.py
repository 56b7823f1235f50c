"""the fields a snapshot can store beside the positions (config snapshot_fields): measured
at the snapshot's state without touching the simulation, their datasets, appends and reads.

With "forces", every snapshot stores per particle

    /snapshots/force     (n_snapshots, N, 2) [k_e/D] elastic force F_x, F_y (Eq. 2)
    /snapshots/torque    (n_snapshots, N) [k_e] elastic torque tau (Eq. 3)
    /snapshots/z         (n_snapshots, N) int32 contact number: contacting arm pairs of the
                         particle, a side-to-side one counted twice (Sec. 5.1), so that the
                         mean of z over particles is the time series' Z
    /snapshots/component (2,) "x", "y": the last axis of force

and with "contacts" the contact list, every contacting arm pair, as flat datasets

    /contacts/i, j       (n_contacts,) int32 the two particles (i < j in list order)
    /contacts/a, b       (n_contacts,) int32 their arms (rows of /shape/arms)
    /contacts/r          (n_contacts,) [D] the distance between the two spines
    /contacts/point      (n_contacts, 2) [D] contact point (midway between the spines'
                         closest points) relative to particle i's centre pos[i, :2]
    /contacts/normal     (n_contacts, 2) unit normal, pointing into i
    /contacts/force      (n_contacts, 2) [k_e/D] force on i (j gets minus it)
    /contacts/separation (n_contacts, 2) [D] r_j - r_i, the Lees-Edwards minimum image
    /contacts/side       (n_contacts,) int8 1 for a side-to-side contact (Sec. 5.1)
    /contacts/contact    (n_contacts,) int64 the row's index, and /contacts/component (2,)
                         "x", "y": the dimension scales of the datasets above (rows, and
                         the last axis of the (n_contacts, 2) ones), so that netCDF readers
                         (xarray's h5netcdf engine) open the group; a file of an older
                         sheargear lacks both, and its contacts read the same

indexed per snapshot by /snapshots/contact_start and /snapshots/contact_count
(n_snapshots,) int64: snapshot k's contacts are rows start[k] : start[k] + count[k], in the
order of probe.Contacts. A snapshot's fields are the force evaluation at its positions,
box strain and gamma_dot, computed on neighbour lists of their own (probe.forces_at,
contacts_at), bit for bit what Simulation.forces() gives there; measuring never changes the
simulation. The datasets are created with the file and appended by the checkpoint
transaction that appends the positions, so a checkpoint holds both or neither.
"""

import numpy as np

from sheargear.analysis.particle_fields import contact_numbers
from sheargear.model.probe import Contacts, contacts_at, forces_at

__all__ = ["CONTACT_COLUMNS", "UNITS", "append", "create", "measure", "nbytes", "read",
           "read_contacts", "stored"]

# /contacts datasets: (name, dtype, columns, units)
CONTACT_COLUMNS = (("i", "i4", 0, "1"), ("j", "i4", 0, "1"), ("a", "i4", 0, "1"),
                   ("b", "i4", 0, "1"), ("r", "f8", 0, "D"), ("point", "f8", 2, "D"),
                   ("normal", "f8", 2, "1"), ("force", "f8", 2, "k_e/D"),
                   ("separation", "f8", 2, "D"), ("side", "i1", 0, "1"))
UNITS = {"force": "k_e/D", "torque": "k_e", "z": "1", "component": "1",
         "contact_start": "1", "contact_count": "1", "contact": "1"}
LONG_NAMES = {
    "force": "elastic force on the particle, Eq. (2)",
    "torque": "elastic torque on the particle, Eq. (3)",
    "z": "contacting arm pairs of the particle, side-to-side counted twice",
    "contact_start": "first row of the snapshot's contacts in /contacts",
    "contact_count": "rows of the snapshot's contacts in /contacts",
    "point": "contact point relative to particle i's centre",
    "normal": "unit contact normal, into particle i",
    "force/contacts": "contact force on particle i",
    "separation": "r_j - r_i, Lees-Edwards minimum image",
    "r": "distance between the spines",
    "side": "1: side-to-side contact (Sec. 5.1)",
    "contact": "row of the contact list",
}
CHUNK = 1024
# bytes of one contact's row: the columns of CONTACT_COLUMNS (89) and its index (8)
ROW_BYTES = 97


def measure(sim, fields):
    """The fields (a tuple of config.schema.SNAPSHOT_FIELDS) at sim's state, as a dict:
    force (N, 2) [k_e/D], torque (N,) [k_e], z (N,) int32 with "forces"; contacts (a
    probe.Contacts) with "contacts". Reads sim, never changes it."""
    system = sim.system
    contacts = contacts_at(system, sim.pos, sim.box_strain)
    out = {}
    if "forces" in fields:
        forces, _ = forces_at(system, sim.pos, sim.box_strain, sim.gamma_dot)
        out.update(force=forces[:, :2].copy(), torque=forces[:, 2].copy(),
                   z=contact_numbers(contacts, system.N))
    if "contacts" in fields:
        out["contacts"] = contacts
    return out


def create(f, fields, N, clock):
    """The empty datasets of the fields in the run file f (creation time: SWMR allows no new
    objects later), with units, long names and the snapshots' dimension scales (clock the
    name of the scale along their rows)."""
    sn = f["snapshots"]
    scale = sn[clock]
    made = []
    if "forces" in fields:
        sn.create_dataset("component", data=np.array([b"x", b"y"], dtype="S1"))
        sn["component"].make_scale("component")
        sn["component"].attrs["units"] = UNITS["component"]
        made += [sn.create_dataset("force", shape=(0, N, 2), maxshape=(None, N, 2),
                                   dtype="f8", chunks=(1, N, 2)),
                 sn.create_dataset("torque", shape=(0, N), maxshape=(None, N), dtype="f8",
                                   chunks=(1, N)),
                 sn.create_dataset("z", shape=(0, N), maxshape=(None, N), dtype="i4",
                                   chunks=(1, N))]
        sn["force"].dims[2].attach_scale(sn["component"])
    if "contacts" in fields:
        made += [sn.create_dataset(name, shape=(0,), maxshape=(None,), dtype="i8",
                                   chunks=(256,)) for name in ("contact_start", "contact_count")]
        _create_contacts(f)
    aux = " ".join(k for k in ("strain", "time", "step", "box_strain", "box_offset")
                   if k != clock)
    for ds in made:
        name = ds.name.rsplit("/", 1)[1]
        ds.attrs["units"] = UNITS[name]
        ds.attrs["long_name"] = LONG_NAMES[name]
        ds.attrs["coordinates"] = aux
        ds.dims[0].attach_scale(scale)
        if ds.ndim > 1:
            ds.dims[1].attach_scale(sn["particle"])


def _create_contacts(f):
    """The empty /contacts group: its columns, and their dimension scales (the row index
    along their rows, the component along the last axis of the (n_contacts, 2) ones)."""
    g = f.create_group("contacts")
    row = g.create_dataset("contact", shape=(0,), maxshape=(None,), dtype="i8",
                           chunks=(CHUNK,))
    row.make_scale("contact")
    component = g.create_dataset("component", data=np.array([b"x", b"y"], dtype="S1"))
    component.make_scale("component")
    for ds in (row, component):
        ds.attrs["units"] = UNITS[ds.name.rsplit("/", 1)[1]]
    row.attrs["long_name"] = LONG_NAMES["contact"]
    for name, dtype, cols, units in CONTACT_COLUMNS:
        shape = (0, cols) if cols else (0,)
        ds = g.create_dataset(name, shape=shape, maxshape=(None, *shape[1:]), dtype=dtype,
                              chunks=(CHUNK, *shape[1:]))
        ds.attrs["units"] = units
        ds.attrs["long_name"] = LONG_NAMES.get(
            "force/contacts" if name == "force" else name, "particle or arm index")
        ds.dims[0].attach_scale(row)
        if cols:
            ds.dims[1].attach_scale(component)


def stored(f):
    """The fields a run file stores: a tuple of "forces", "contacts"."""
    sn = f["snapshots"]
    return tuple(name for name, ds in (("forces", "force"), ("contacts", "contact_start"))
                 if ds in sn)


def nbytes(records, N):
    """An upper bound on what appending the fields of records (measure's dicts, or None)
    adds to the file [bytes], a chunk more at each end of the contact list."""
    total = 0
    for rec in records:
        if rec is None:
            continue
        if "force" in rec:
            total += N * (16 + 8 + 4)
        if "contacts" in rec:
            total += 16 + len(rec["contacts"]) * ROW_BYTES
    return total + (2 * CHUNK * ROW_BYTES if any(r and "contacts" in r for r in records)
                    else 0)


def append(f, n_p, records):
    """Append the fields of records (one measure dict per new snapshot) after the first n_p
    committed snapshots, inside the caller's transaction; rows past them (written after the
    last checkpoint) are overwritten. Nothing for a file without fields."""
    have = stored(f)
    if not have:
        return
    sn = f["snapshots"]
    if "forces" in have:
        for name in ("force", "torque", "z"):
            _append(sn[name], n_p, [rec[name] for rec in records])
    if "contacts" in have:
        start, count = sn["contact_start"], sn["contact_count"]
        n_c = int(start[n_p - 1] + count[n_p - 1]) if n_p > 0 else 0
        counts = np.array([len(rec["contacts"]) for rec in records], dtype=np.int64)
        _append(start, n_p, n_c + np.concatenate([[0], np.cumsum(counts)[:-1]])
                if len(counts) else counts)
        _append(count, n_p, counts)
        g = f["contacts"]
        for name, dtype, cols, _ in CONTACT_COLUMNS:
            parts = [np.asarray(getattr(rec["contacts"], name)).astype(dtype)
                     for rec in records]
            values = (np.concatenate(parts) if parts
                      else np.zeros((0, cols) if cols else (0,), dtype=dtype))
            _append(g[name], n_c, values)
        if "contact" in g:   # a file of an older sheargear lacks it
            _append(g["contact"], n_c, np.arange(n_c, n_c + int(counts.sum()), dtype=np.int64))


def _append(ds, n0, values):
    values = np.asarray(values)
    ds.resize(n0 + len(values), axis=0)
    if len(values):
        ds[n0:] = values


def read(f, n):
    """The per-particle fields of the first n snapshots of the open run file f: a dict of
    force (n, N, 2) [k_e/D], torque (n, N) [k_e], z (n, N) int32; empty without "forces"."""
    sn = f["snapshots"]
    if "force" not in sn:
        return {}
    return {name: sn[name][:n] for name in ("force", "torque", "z")}


def read_contacts(f, k, n):
    """The contact list of snapshot k (0 <= k < n, the committed snapshots) of the open run
    file f as a probe.Contacts, or None without "contacts"."""
    sn = f["snapshots"]
    if "contact_start" not in sn:
        return None
    if not 0 <= k < n:
        raise IndexError(f"snapshot {k} is not one of the {n} committed snapshots")
    s, c = int(sn["contact_start"][k]), int(sn["contact_count"][k])
    g = f["contacts"]
    col = {name: g[name][s:s + c] for name, *_ in CONTACT_COLUMNS}
    return Contacts(col["i"].astype(np.int64), col["j"].astype(np.int64),
                    col["a"].astype(np.int64), col["b"].astype(np.int64), col["r"],
                    col["point"], col["normal"], col["force"], col["separation"],
                    col["side"].astype(bool))
