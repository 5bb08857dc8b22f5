"""Every number `antagonist reproduce` writes, against the output of commit ae69321.

The fixture ``tests/fixtures/ae69321`` holds every CSV of that commit's reproduction, thinned to
data rows 0, 100, 200, ... and the last row (files of at most 100 rows whole), with the text lines
copied unchanged; its README says how it was made. The tests run nothing themselves: each
reads the shared reproduction of the current code (``reproduction_dir`` in conftest.py) and checks
one file.

Rows are matched by index (the thinning rule applied to the current file's row count), and the
first column (``time``, or the ``alpha`` / ``a1`` grid of the static figures) must agree at every
matched row before anything else is compared. The header must be the same names in the same order.

The comparison rule, per value (a: reference, b: current, S: the largest |value| of that column
among the fixture's rows):

* Identical text passes. Otherwise, by default,
  ``|a - b| <= 1e-12 * max(|a|, |b|) + max(1e-10 * S, 1e-300)``.
  The relative term is the rebuild's budget for reordered arithmetic. The ``1e-10 * S`` floor is
  needed because the CSVs carry 12 significant digits (``%.12g``): a one-ulp change of an input
  flips the 12th digit of values all over the output, by up to 1e-11 of S, and by far more than
  1e-12 of the value where a signal crosses zero (``error``, ``omega``). Changing the pulley
  radius (up and down), the inertia, the lever mass or its length by one ulp, or the Fig. 8
  obstacle's angle by 1e-13 rad, moved no value outside the Fig. 8 contact by more than
  6.5e-12 * S; the floor is at least ten units of the 12th digit of the column's largest value.
* Fig. 8 runs from the collision on (t >= 2.0 s; every ``fig8*`` file, and the Fig. 8 runs in
  ``ambiguity-adaptation-gain`` and ``ambiguity-collision``): angle columns (alpha,
  compliant_reference, error and the collision study's alpha_*) within 1e-3 rad; the others
  within 1e-3 * S, the same one part in a thousand of their range that 1e-3 rad is of the lever's
  ~1 rad swing. With the shipped gains and controller the contact settles: the perturbations
  above moved these values by at most 2e-10 rad and 6.4e-8 * S, so this is generous.
  ``reference`` is the commanded trajectory, a function of time alone, and keeps the default rule.
* Runs whose contact bounces (BOUNCING below: the literal adaptation gain and the backward
  spindle derivative), during 2.0 <= t < 6.0 s (the obstacle acts from 2 to 4 s; the lever has
  settled again by 6 s): the perturbations above moved alpha by up to 6.5e-3 rad and K* by
  0.022 Nm/rad, and flipped the contact on or off at single samples, which changes the load
  torque, the compliant reference (it contains tau_L / K*), the error, K_comp and the activations
  by up to their whole range. There only alpha (within 2e-2 rad) and K*, K*_S (within
  0.1 Nm/rad) are compared; from 6 s on the Fig. 8 rule above applies again.

No CSV is excluded: none holds wall times or other run-dependent values (two runs of
``antagonist reproduce``, on ae69321 and on the current code, wrote byte-identical CSVs).
"""

from __future__ import annotations

from pathlib import Path

import pytest

FIXTURE = Path(__file__).parent / "fixtures" / "ae69321"
FIXTURE_FILES = sorted(p.relative_to(FIXTURE).as_posix() for p in FIXTURE.rglob("*.csv"))

RTOL = 1e-12  # relative, for reordered arithmetic
SCALE_TOL = 1e-10  # of the column's largest |value|: >= ten units of its 12th printed digit
TINY = 1e-300  # absolute floor, for columns of zeros

COLLISION_T = 2.0  # s: the Fig. 8 obstacle's start
SETTLED_T = 6.0  # s: a bouncing contact's effect has died out
ANGLE_TOL = 1e-3  # rad, Fig. 8 from the collision on
FIG8_SCALE_TOL = 1e-3  # of the column's largest |value|, the same for the other columns
BOUNCE_ALPHA_TOL = 2e-2  # rad, bouncing contact
BOUNCE_K_TOL = 0.1  # Nm/rad, bouncing contact

# The Fig. 8 runs among the other files: the adaptation-gain study's two K* traces come from
# Fig. 8 (calibrated) runs; the collision study is the Fig. 8 contact under three controllers.
FIG8_FILES = {"figures/ambiguity-adaptation-gain.csv", "figures/ambiguity-collision.csv"}
ANGLES = {"alpha", "compliant_reference", "error"}
# (file, column) pairs whose contact bounces, or None for every column of the file.
BOUNCING = {
    "figures/fig8-paper-literal-gain.csv": None,
    "figures/fig8-calibrated-literal-gain.csv": None,
    "figures/ambiguity-adaptation-gain.csv": {"k_star_paper"},
    "figures/ambiguity-collision.csv": {"alpha_backward_2000", "tau_load_backward_2000"},
}
BOUNCE_COMPARED = {"alpha": BOUNCE_ALPHA_TOL, "alpha_backward_2000": BOUNCE_ALPHA_TOL}
BOUNCE_COMPARED |= dict.fromkeys(("k_star", "k_star_s", "k_star_paper"), BOUNCE_K_TOL)

MAX_REPORTED = 25  # failure lines shown per file


def kept_rows(n: int) -> list[int]:
    """The data rows the fixture keeps of a file with ``n`` data rows (the README's rule)."""
    if n <= 100:
        return list(range(n))
    rows = list(range(0, n, 100))
    if rows[-1] != n - 1:
        rows.append(n - 1)
    return rows


def read_lines(path: Path) -> tuple[list[str], list[str]]:
    lines = path.read_text().splitlines()
    return lines[0].split(","), lines[1:]


def is_fig8(name: str) -> bool:
    return Path(name).name.startswith("fig8") or name in FIG8_FILES


def allowed(name: str, column: str, t: float, a: float, b: float, scale: float) -> float | None:
    """The largest |a - b| accepted for one value, or None if it is not compared."""
    default = RTOL * max(abs(a), abs(b)) + max(SCALE_TOL * scale, TINY)
    if column == "reference" or not is_fig8(name) or t < COLLISION_T:
        return default
    bouncing = name in BOUNCING and (BOUNCING[name] is None or column in BOUNCING[name])
    if bouncing and t < SETTLED_T:
        return BOUNCE_COMPARED.get(column)
    angle = column in ANGLES or column.startswith("alpha_")
    return max(default, ANGLE_TOL if angle else FIG8_SCALE_TOL * scale)


def compare(name: str, reference: Path, current: Path) -> list[str]:
    """Failure lines for one CSV: ``reference`` is the fixture file, ``current`` the new output."""
    if not current.exists():
        return [f"{name}: not written by the current code"]
    ref_header, ref_lines = read_lines(reference)
    cur_header, cur_all = read_lines(current)
    if cur_header != ref_header:
        missing = [c for c in ref_header if c not in cur_header]
        new = [c for c in cur_header if c not in ref_header]
        return [
            f"{name}: header changed: missing columns {missing}, new columns {new}, "
            f"reference order {ref_header}, current order {cur_header}"
        ]
    rows = kept_rows(len(cur_all))
    key = ref_header[0]
    if len(rows) != len(ref_lines):
        last = cur_all[-1].split(",")[0] if cur_all else "none"
        return [
            f"{name}: {len(cur_all)} data rows now (last {key} = {last}); the fixture's "
            f"{len(ref_lines)} rows (last {key} = {ref_lines[-1].split(',')[0]}) need another count"
        ]
    ref_rows = [[float(x) for x in line.split(",")] for line in ref_lines]
    scale = [max(abs(r[j]) for r in ref_rows) for j in range(len(ref_header))]
    failures = []
    for i, ref_line, ref in zip(rows, ref_lines, ref_rows, strict=True):
        cur_line = cur_all[i]
        if cur_line == ref_line:
            continue
        ref_text, cur_text = ref_line.split(","), cur_line.split(",")
        if len(cur_text) != len(ref_text):
            failures.append(f"{name}: data row {i} has {len(cur_text)} values, the header {len(ref_text)}")
            continue
        cur = [float(x) for x in cur_text]
        t = ref[0]
        where = f"{key} = {ref_text[0]}"
        # The row's key first: a shifted grid makes every other comparison meaningless.
        if abs(cur[0] - t) > RTOL * max(abs(cur[0]), abs(t)) + max(SCALE_TOL * scale[0], TINY):
            failures.append(f"{name}: data row {i}: {key} is {ref_text[0]} in the reference, {cur_text[0]} now")
            continue
        for j, column in enumerate(ref_header[1:], start=1):
            a, b = ref[j], cur[j]
            if a == b:
                continue
            tol = allowed(name, column, t, a, b, scale[j])
            if tol is not None and not abs(a - b) <= tol:  # also catches NaN
                failures.append(
                    f"{name}: column {column!r} at {where}: reference {ref_text[j]}, current {cur_text[j]} "
                    f"(|diff| {abs(a - b):.3g} > allowed {tol:.3g})"
                )
    return failures


@pytest.mark.parametrize("name", FIXTURE_FILES)
def test_matches_ae69321(name, reproduction_dir):
    failures = compare(name, FIXTURE / name, reproduction_dir / name)
    shown = failures[:MAX_REPORTED]
    if len(failures) > len(shown):
        shown.append(f"... and {len(failures) - len(shown)} more")
    if failures:
        pytest.fail(f"{len(failures)} value(s) differ from ae69321:\n" + "\n".join(shown), pytrace=False)


def test_fixture_covers_every_reference_csv():
    # ae69321 wrote 27 CSVs, all in figures/: the 16 paper figures (paper and calibrated), the
    # two Fig. 8 runs with the literal gain and the 9 ambiguity studies.
    assert len(FIXTURE_FILES) == 27


# The comparison itself, on small made-up files.


def write(path: Path, header: str, rows: list[str]) -> Path:
    path.write_text("\n".join([header, *rows]) + "\n")
    return path


def test_compare_names_missing_and_new_columns(tmp_path):
    ref = write(tmp_path / "ref.csv", "time,alpha,omega", ["0,1,2"])
    cur = write(tmp_path / "cur.csv", "time,alpha,stiffness", ["0,1,2"])
    (msg,) = compare("figures/x.csv", ref, cur)
    assert msg.startswith("figures/x.csv: header changed: missing columns ['omega'], new columns ['stiffness']")
    write(cur, "time,omega,alpha", ["0,2,1"])
    (msg,) = compare("figures/x.csv", ref, cur)
    assert "missing columns [], new columns []" in msg
    assert "current order ['time', 'omega', 'alpha']" in msg


def test_compare_checks_rows_times_and_values(tmp_path):
    times = [f"{i * 0.001:.12g}" for i in range(250)]
    ref = write(tmp_path / "ref.csv", "time,alpha", [f"{t},0.5" for t in [*times[::100], times[-1]]])
    cur = write(tmp_path / "cur.csv", "time,alpha", [f"{t},0.5" for t in times])
    assert compare("figures/fig3a-paper.csv", ref, cur) == []
    assert "not written" in compare("figures/fig3a-paper.csv", ref, tmp_path / "none.csv")[0]
    write(cur, "time,alpha", [f"{t},0.5" for t in times[:-1]])  # a shorter run: the last row moved
    assert compare("figures/fig3a-paper.csv", ref, cur) == [
        "figures/fig3a-paper.csv: data row 248: time is 0.249 in the reference, 0.248 now"
    ]
    write(cur, "time,alpha", [f"{t},0.5" for t in times[:150]])
    assert "150 data rows now (last time = 0.149)" in compare("figures/fig3a-paper.csv", ref, cur)[0]
    write(cur, "time,alpha", [f"{t},0.5" for t in times[:100]] + ["0.1005,0.5"] + [f"{t},0.5" for t in times[101:]])
    assert compare("figures/fig3a-paper.csv", ref, cur) == [
        "figures/fig3a-paper.csv: data row 100: time is 0.1 in the reference, 0.1005 now"
    ]
    # Last printed digit: allowed. A change in the 10th digit: not.
    rows = [f"{t},0.5" for t in times]
    rows[200] = f"{times[200]},0.500000000001"
    write(cur, "time,alpha", rows)
    assert compare("figures/fig3a-paper.csv", ref, cur) == []
    rows[200] = f"{times[200]},0.5000000001"
    write(cur, "time,alpha", rows)
    (msg,) = compare("figures/fig3a-paper.csv", ref, cur)
    assert msg.startswith("figures/fig3a-paper.csv: column 'alpha' at time = 0.2: reference 0.5, current 0.5000000001")


def test_compare_relaxes_only_fig8_after_the_collision(tmp_path):
    ref = write(tmp_path / "ref.csv", "time,alpha,load_torque", ["1.9,0.5,4", "2.5,0.5,4", "7,0.5,4"])
    off = write(tmp_path / "cur.csv", "time,alpha,load_torque", ["1.9,0.5,4", "2.5,0.5009,4.003", "7,0.5009,4.003"])
    assert compare("figures/fig8-paper.csv", ref, off) == []
    assert len(compare("figures/fig7a-paper.csv", ref, off)) == 4  # not a Fig. 8 run: strict
    write(off, "time,alpha,load_torque", ["1.9,0.5000001,4", "2.5,0.502,4.005", "7,0.5,4"])
    failures = compare("figures/fig8-paper.csv", ref, off)
    assert [m.split(":")[1] for m in failures] == [
        " column 'alpha' at time = 1.9",
        " column 'alpha' at time = 2.5",
        " column 'load_torque' at time = 2.5",
    ]
    # Bouncing contact: only alpha (2e-2 rad) until 6 s, load torque not compared.
    bouncing = compare("figures/fig8-paper-literal-gain.csv", ref, off)
    assert [m.split(":", 1)[1] for m in bouncing] == [failures[0].split(":", 1)[1]]
