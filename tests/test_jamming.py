"""tests of the phi_J bracket on synthetic summary tables with known answers."""

import csv
import math

import pytest

from sheargear.analysis.jamming import (
    REQUIRED_COLUMNS,
    estimate_jamming,
    format_jamming_table,
    lower_bound_phi_1,
    upper_bound_phi_2,
    write_jamming_csv,
)

PHIS = [0.50, 0.52, 0.54, 0.56, 0.58, 0.60, 0.62, 0.64]


def synthetic_rows(shape="cross(alpha=4,beta=0.5)", phi_agree=0.58, phi_z=0.6130, rates=(1e-6, 1e-5),
                   phis=PHIS, slope=25.0):
    """A table in which the answers are known by construction.

    p/gamma_dot = 100 +- 1 at the smaller rates and 100.2 +- 1 at the largest up to phi_agree
    (0.14 combined sigma apart: agreement), then p ~ p_0, a yield stress, so p/gamma_dot differs
    by the ratio of the rates, far beyond 2 sigma. Z = 6 + slope (phi - phi_z), linear, so the
    interpolated crossing is exactly phi_z.
    """
    rows = []
    for g in rates:
        for phi in phis:
            if phi <= phi_agree + 1e-12:
                p = 100.0 * (1 + 0.002 * (g == rates[-1]))
            else:
                p = 100.0 * (1 + 10 * (phi - phi_agree)) * (1e-5 / g)  # yield stress: p/g ~ 1/g
            rows.append(dict(shape=shape, phi=phi, gamma_dot=g, p_over_gamma_dot=p,
                             p_over_gamma_dot_err=0.01 * p, Z=6.0 + slope * (phi - phi_z), Z_err=0.05))
    return rows


def test_known_bracket_is_recovered():
    (e,) = estimate_jamming(synthetic_rows(phi_agree=0.58, phi_z=0.6130))
    assert e.gamma_dot_1 == 1e-6 and e.gamma_dot_2 == 1e-5
    assert e.phi_1 == pytest.approx(0.58, abs=1e-12)
    assert e.phi_2 == pytest.approx(0.6130, abs=1e-12)  # linear Z: interpolation is exact
    assert e.phi_J == pytest.approx((0.58 + 0.6130) / 2, abs=1e-12)
    assert e.phi_J_err == pytest.approx((0.6130 - 0.58) / 2, abs=1e-12)
    assert e.note == ""


def test_crossing_on_a_grid_point_is_that_point():
    (e,) = estimate_jamming(synthetic_rows(phi_z=0.60))
    assert e.phi_2 == pytest.approx(0.60, abs=1e-12)


def test_rates_are_the_two_smallest():
    rows = synthetic_rows(rates=(1e-6, 1e-5)) + synthetic_rows(rates=(1e-4,))
    (e,) = estimate_jamming(rows)
    assert (e.gamma_dot_1, e.gamma_dot_2) == (1e-6, 1e-5)


def test_two_shapes_are_handled_separately():
    rows = synthetic_rows("rod", phi_agree=0.54, phi_z=0.571) + synthetic_rows("staple", phi_agree=0.60,
                                                                               phi_z=0.633)
    rod, staple = estimate_jamming(rows)
    assert (rod.shape, staple.shape) == ("rod", "staple")
    assert (rod.phi_1, rod.phi_2) == (pytest.approx(0.54), pytest.approx(0.571))
    assert (staple.phi_1, staple.phi_2) == (pytest.approx(0.60), pytest.approx(0.633))


def test_agreement_threshold_k():
    # a = 100 +- 1, b = 103 +- 1: |a - b| = 3 = 2.12 sigma_combined (sqrt 2). Agree for k = 2.5, not k = 2.
    r1 = [dict(shape="s", phi=0.5, gamma_dot=1e-6, p_over_gamma_dot=100.0, p_over_gamma_dot_err=1.0,
               Z=1.0, Z_err=0.1)]
    r2 = [dict(r1[0], gamma_dot=1e-5, p_over_gamma_dot=103.0)]
    assert lower_bound_phi_1(r1, r2, k=2.5)[0] == 0.5
    assert math.isnan(lower_bound_phi_1(r1, r2, k=2.0)[0])


def test_phi_1_is_the_largest_agreeing_phi_even_after_a_disagreement():
    # The paper's wording taken literally: disagreement at 0.54 does not stop agreement at 0.58
    # from counting; the note records it.
    rows = synthetic_rows(phi_agree=0.58)
    for r in rows:
        if r["phi"] == 0.54 and r["gamma_dot"] == 1e-5:
            r["p_over_gamma_dot"] *= 1.5
    (e,) = estimate_jamming(rows)
    assert e.phi_1 == pytest.approx(0.58)
    assert "0.54" in e.note


def test_phi_values_that_differ_in_the_last_bits_still_match():
    rows = synthetic_rows()
    for r in rows:
        if r["gamma_dot"] == 1e-5:
            r["phi"] = r["phi"] * (1 + 1e-15)
    (e,) = estimate_jamming(rows)
    assert e.phi_1 == pytest.approx(0.58)


def test_missing_second_rate_gives_nan_phi_1_with_note():
    (e,) = estimate_jamming(synthetic_rows(rates=(1e-6,)))
    assert math.isnan(e.phi_1) and math.isnan(e.gamma_dot_2) and math.isnan(e.phi_J)
    assert e.phi_2 == pytest.approx(0.6130)
    assert "one strain rate" in e.note


def test_no_crossing_gives_nan_phi_2_with_note():
    (e,) = estimate_jamming(synthetic_rows(phi_z=0.9))  # Z < 6 at every phi in the table
    assert math.isnan(e.phi_2) and math.isnan(e.phi_J)
    assert e.phi_1 == pytest.approx(0.58)
    assert "Z < Z_iso" in e.note


def test_crossing_below_the_data_is_not_extrapolated():
    (e,) = estimate_jamming(synthetic_rows(phi_z=0.40))
    assert math.isnan(e.phi_2)
    assert "smallest phi" in e.note


def test_no_common_phi_gives_nan_with_note():
    rows = synthetic_rows(rates=(1e-6,), phis=PHIS[::2]) + synthetic_rows(rates=(1e-5,), phis=PHIS[1::2])
    (e,) = estimate_jamming(rows)
    assert math.isnan(e.phi_1)
    assert "no phi" in e.note


def test_z_iso_parameter_moves_the_crossing():
    # Z = 6 + 25 (phi - 0.613) reaches 5 at phi = 0.613 - 1/25 = 0.573.
    assert upper_bound_phi_2(synthetic_rows(rates=(1e-6,)), z_iso=5.0)[0] == pytest.approx(0.573)


def test_repeated_runs_are_combined_by_inverse_variance():
    base = dict(shape="s", gamma_dot=1e-6, Z=5.0, Z_err=0.1, p_over_gamma_dot_err=1.0)
    r1 = [dict(base, phi=0.5, p_over_gamma_dot=100.0), dict(base, phi=0.5, p_over_gamma_dot=104.0,
                                                             p_over_gamma_dot_err=2.0)]
    # Weights 1 and 1/4: mean (100 + 104/4)/1.25 = 100.8 with error 1/sqrt(1.25) = 0.894, so
    # with k = 2 a value b +- 0 at the other rate agrees iff |b - 100.8| <= 1.789:
    # b = 102.9 (2.1 away) disagrees, b = 102.5 (1.7 away) agrees.
    r_disagree = [dict(base, phi=0.5, gamma_dot=1e-5, p_over_gamma_dot=102.9, p_over_gamma_dot_err=0.0)]
    r_agree = [dict(r_disagree[0], p_over_gamma_dot=102.5)]
    assert math.isnan(lower_bound_phi_1(r1, r_disagree)[0])
    assert lower_bound_phi_1(r1, r_agree)[0] == 0.5


def test_csv_round_trip(tmp_path):
    src = tmp_path / "summary.csv"
    rows = synthetic_rows("rod") + synthetic_rows("cross(alpha=4,beta=0.5)", phi_z=0.9)
    with open(src, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(REQUIRED_COLUMNS) + ["extra"])
        w.writeheader()
        for r in rows:
            w.writerow(dict(r, extra="ignored"))
    from_csv = estimate_jamming(src)
    from_dicts = estimate_jamming(rows)
    assert [e.shape for e in from_csv] == ["rod", "cross(alpha=4,beta=0.5)"]
    for a, b in zip(from_csv, from_dicts):
        assert a.phi_1 == b.phi_1 and a.note == b.note
        assert a.phi_2 == pytest.approx(b.phi_2, abs=1e-15) or (math.isnan(a.phi_2) and math.isnan(b.phi_2))

    out = tmp_path / "jamming.csv"
    write_jamming_csv(from_csv, out)
    with open(out, newline="") as f:
        back = list(csv.DictReader(f))
    assert [r["shape"] for r in back] == ["rod", "cross(alpha=4,beta=0.5)"]
    assert float(back[0]["phi_2"]) == from_csv[0].phi_2  # repr round-trips floats exactly
    assert math.isnan(float(back[1]["phi_2"]))


def test_empty_cells_are_missing_data_not_errors():
    rows = synthetic_rows(rates=(1e-6,))
    rows[0]["Z"] = ""
    (e,) = estimate_jamming(rows)
    assert e.phi_2 == pytest.approx(0.6130)


def test_malformed_table_raises_naming_the_column():
    rows = synthetic_rows()
    del rows[3]["Z_err"]
    with pytest.raises(ValueError, match="Z_err"):
        estimate_jamming(rows)
    rows = synthetic_rows()
    rows[0]["phi"] = "high"
    with pytest.raises(ValueError, match="'phi'.*'high'"):
        estimate_jamming(rows)


def test_format_table_is_aligned():
    estimates = estimate_jamming(synthetic_rows("rod") + synthetic_rows("a-much-longer-shape-label", phi_z=0.9))
    lines = format_jamming_table(estimates).splitlines()
    assert len(lines) == 3
    assert lines[0].startswith("shape")
    # every numeric column ends at the same character position in each line
    col = lines[0].index("phi_J") + len("phi_J")
    assert all(line[col - 1] != " " and (len(line) == col or line[col] == " ") for line in lines)
    assert "nan" in lines[2]


def test_empty_table_gives_no_estimates():
    assert estimate_jamming([]) == []


def test_inverted_bounds_are_noted():
    # p/gamma_dot agrees up to 0.62 but Z = 6 already at 0.55: phi_2 < phi_1.
    (e,) = estimate_jamming(synthetic_rows(phi_agree=0.62, phi_z=0.55))
    assert e.phi_J_err == pytest.approx((0.62 - 0.55) / 2)
    assert "inverted" in e.note
