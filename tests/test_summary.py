"""the printed summary table: long notes are shortened, the file keeps them whole."""

from sheargear.summary import COLUMNS, NOTES_SHOWN, format_table, short_notes

WHY = "blocks of 64 are shorter than 3 (tau_int - 1) = 150.2"


def row_with(notes):
    row = {name: 1.0 for name, _ in COLUMNS}
    row.update({f"{name}_err": 0.1 for name, _ in COLUMNS})
    row.update(n_samples=1200, correlation_strain=0.3, reliable=not notes, notes=notes)
    return row


def test_short_notes_print_whole():
    notes = f"pressure: {WHY}"
    assert short_notes(notes) == notes
    assert format_table(row_with(notes)).splitlines()[-1] == f"notes: {notes}"


def test_long_notes_name_every_unreliable_observable_once():
    # as summary.summarize writes them: "name: why" joined by "; ", a multi-series
    # observable's own notes joined the same way
    bad = ["pressure", "p_over_gamma_dot", "pxy", "S2", "Z", "rotation"]
    parts = [f"{name}: {WHY}" for name in bad[:3]]
    parts.append(f"S2: series[0]: {WHY}; series[1]: {WHY}")
    parts += [f"{name}: {WHY}" for name in bad[4:]]
    notes = "; ".join(parts)
    assert len(notes) > NOTES_SHOWN
    line = format_table(row_with(notes)).splitlines()[-1]
    assert len(line) < NOTES_SHOWN
    named = line.split("errors unreliable for ")[1].split("; first:")[0].split(", ")
    assert sorted(named) == sorted(bad)   # theta2 and pyy are not named: they had no note
    assert f"first: pressure: {WHY}" in line
