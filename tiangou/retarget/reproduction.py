"""The reproduction table: each claim of the paper's §IV-A against the ablation, under each reading and rate.

A claim is one figure the paper quotes (e.g. "CAR reduces the foot position error by 37 % on average against
IK") with the ablation column and the gaits it is measured on. :func:`reproduction_table` computes the same
figure from an ablation table (:func:`tiangou.retarget.ablation.ablation_table`) for every (reading, rate)
group, and a verdict per group:

- ``holds``: the sign is the paper's and the size is within a factor :data:`SIZE_FACTOR` of it (for an
  "under x %" claim: the magnitude is under x; for "down in every gait": it is down in every gait run);
- ``sign only``: the sign is the paper's, the size is not;
- ``no``: the sign is not the paper's;
- :data:`NOT_IN_RUN` (``n/a (not in this run)``): the figure cannot be computed from this run's cells (its
  gaits, its variants or its reference variant were not run, e.g. the turn claim on ``--gaits Trot --gaits
  Pace``), or ``n/a (reference ≈ 0)``: the change is taken against a reference that is zero but for rounding
  (the exact IK backend's foot error against its own targets), so the percentage measures nothing.

The claim's ``status`` sums its row up over the groups where it could be measured: ``reproduced`` (holds in
every one), ``reproduced only under <groups>``, ``sign only`` (the sign holds somewhere, the size nowhere),
``not reproduced``, or, measurable nowhere, :data:`NOT_IN_RUN` (no such cells in any group) or
``n/a (reference ≈ 0)``. The figures are what this platform measures; nothing is tuned towards the paper's numbers.

Every n/a text is longer than "n/a", so a CSV read back with pandas' defaults keeps it as text;
:func:`read_reproduction` reads the CSV back with every text column as written.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from tiangou.retarget.ablation import group_label, groups

#: "rough size": the measured change is within this factor of the paper's
SIZE_FACTOR = 3.0
#: the verdict (and the status) of a claim this run's gaits, rates or variants cannot measure
NOT_IN_RUN = "n/a (not in this run)"
#: the verdict of a change against a reference that is zero but for rounding (:data:`FLOORS`)
REFERENCE_ZERO = "n/a (reference ≈ 0)"


@dataclass(frozen=True)
class Claim:
    """One quoted figure of §IV-A.

    kind: ``change`` (a signed % change of ``column`` of ``variant``), ``under`` (|change| below ``paper``
    %, the largest over ``variant``'s alternatives separated by '|') or ``every_gait`` (``column`` of
    ``variant`` lower than the reference in every gait). gaits: where it is measured (empty: the mean over
    all gaits run; several: their mean); the first gait of the list that was run is used when ``pick`` is
    ``first``.
    """

    name: str
    text: str
    variant: str
    column: str
    paper: float
    kind: str = "change"
    gaits: tuple[str, ...] = ()
    pick: str = "mean"


#: error: Eq. 4 against the targets each method aims at (the paper's column); joint velocity: Eq. 5 mean;
#: slip: Eq. 6 over the contact set z < eps, cumulative (the relative changes do not depend on the rate's
#: normalisation)
CLAIMS: tuple[Claim, ...] = (
    Claim("car_vs_ik_error", "CAR vs IK: foot position error −37 % (mean over gaits)", "car",
          "paper_ee_pos_l2_mm_vs_ik_pct", -37.0),
    Claim("car_vs_ik_joint_vel", "CAR vs IK: joint velocity −45 % (mean over gaits)", "car",
          "joint_vel_l2_vs_ik_pct", -45.0),
    Claim("car_vs_ik_slip", "CAR vs IK: foot slip down in every gait", "car", "paper_foot_slip_cum_mm_vs_ik_pct",
          0.0, kind="every_gait"),
    Claim("cc_error", "CC removed: foot position error +138 % (Trot)", "car-cc", "paper_ee_pos_l2_mm_vs_car_pct",
          138.0, gaits=("Trot",), pick="first"),
    Claim("cc_slip", "CC removed: foot slip +101 % (Pace)", "car-cc", "paper_foot_slip_cum_mm_vs_car_pct", 101.0,
          gaits=("Pace",), pick="first"),
    Claim("jl_joint_vel", "JL removed: joint velocity +131 % (Trot)", "car-jl", "joint_vel_l2_vs_car_pct", 131.0,
          gaits=("Trot",), pick="first"),
    Claim("rs_slip_turns", "RS removed: foot slip +15 % in turns", "car-rs", "paper_foot_slip_cum_mm_vs_car_pct", 15.0,
          gaits=("Turn Left", "Turn Right")),
    Claim("rs_error", "RS removed: foot position error under 1 % (mean over gaits)", "car-rs",
          "paper_ee_pos_l2_mm_vs_car_pct", 1.0, kind="under"),
    Claim("ws_hz_joint_vel", "WS or HZ removed: joint velocity under 10 % (mean over gaits)", "car-ws|car-hz",
          "joint_vel_l2_vs_car_pct", 10.0, kind="under"),
)


#: below these a reference metric is zero but for rounding (per gait): the exact IK's own foot error is ~5e-4 mm
FLOORS: dict[str, float] = {"paper_ee_pos_l2_mm": 1e-2, "paper_ee_pos_l2_raw_mm": 1e-2, "ee_pos_l2": 1e-5,
                            "ee_pos_l2_raw": 1e-5, "paper_foot_slip_mm": 1e-2, "paper_foot_slip_cum_mm": 1e-2,
                            "foot_slip": 1e-5}


def _reference_vanishes(claim: Claim, cells: Any) -> bool:
    """Whether, in any gait of the claim, the change is taken against a reference that is zero in all but
    rounding (below :data:`FLOORS`, or 1e-4 of the variant's value): its relative change then measures
    nothing the paper's does."""
    for tag, ref in (("_vs_ik_pct", "ik"), ("_vs_car_pct", "car")):
        if claim.column.endswith(tag):
            base = claim.column[: -len(tag)]
            reference, variant = cells(ref), cells(claim.variant)
            if base not in reference or not len(reference) or not len(variant):
                return False
            r = reference.groupby("gait")[base].mean().abs()
            v = variant.groupby("gait")[base].mean().abs().reindex(r.index)
            return bool(((r <= FLOORS.get(base, 0.0)) | (r <= 1e-4 * v)).any())
    return False


def _value(claim: Claim, sub: pd.DataFrame) -> tuple[float, str]:
    """The claim's figure in one group and its verdict."""
    def cells(variant: str) -> pd.DataFrame:
        rows = sub[sub["variant"] == variant]
        if claim.gaits:
            run = [g for g in claim.gaits if g in set(rows["gait"])]
            run = run[:1] if claim.pick == "first" else run
            rows = rows[rows["gait"].isin(run)]
        return rows

    if claim.column not in sub:
        return float("nan"), NOT_IN_RUN
    if claim.kind != "under" and _reference_vanishes(claim, cells):
        rows = cells(claim.variant)
        return float(np.nanmean(rows[claim.column].to_numpy(float))) if len(rows) else float("nan"), REFERENCE_ZERO
    if claim.kind == "every_gait":
        rows = cells(claim.variant)
        vals = rows[claim.column].to_numpy(float)
        if not len(vals) or np.isnan(vals).all():
            return float("nan"), NOT_IN_RUN
        down = int((vals < 0).sum())
        mean = float(np.nanmean(vals))
        verdict = "holds" if down == len(vals) else ("sign only" if mean < 0 else "no")
        return mean, verdict + f" ({down}/{len(vals)} gaits down)"
    if claim.kind == "under":
        worst = float("nan")
        for variant in claim.variant.split("|"):
            vals = cells(variant)[claim.column].to_numpy(float)
            if len(vals) and not np.isnan(vals).all():
                v = float(np.nanmean(vals))
                worst = v if np.isnan(worst) or abs(v) > abs(worst) else worst
        if np.isnan(worst):
            return worst, NOT_IN_RUN
        return worst, "holds" if abs(worst) < claim.paper else "no"
    vals = cells(claim.variant)[claim.column].to_numpy(float)
    if not len(vals) or np.isnan(vals).all():
        return float("nan"), NOT_IN_RUN
    v = float(np.nanmean(vals))
    if np.sign(v) != np.sign(claim.paper):
        return v, "no"
    ratio = v / claim.paper
    return v, "holds" if 1.0 / SIZE_FACTOR <= ratio <= SIZE_FACTOR else "sign only"


def _grouped(labels: list[str]) -> str:
    """'a @ 100 Hz', 'a @ 60 Hz', 'b @ 100 Hz' -> 'a (100, 60 Hz); b (100 Hz)'."""
    by: dict[str, list[str]] = {}
    for label in labels:
        head, _, rate = label.partition(" @ ")
        by.setdefault(head, []).append(rate.removesuffix(" Hz"))
    return "; ".join(f"{k} ({', '.join(v)} Hz)" if v[0] else k for k, v in by.items())


def reproduction_table(table: pd.DataFrame) -> pd.DataFrame:
    """One row per claim: the paper's figure, per (reading, rate) group the measured one and its verdict, and
    the claim's status (see module docstring)."""
    labelled = [(group_label(values) or "all", sub) for values, sub in groups(table)]
    rows: list[dict[str, Any]] = []
    for claim in CLAIMS:
        row: dict[str, Any] = {"claim": claim.name, "paper": claim.text, "column": claim.column}
        held, signed = [], []
        for label, sub in labelled:
            value, verdict = _value(claim, sub)
            row[f"{label} [%]"] = value
            row[f"{label} verdict"] = verdict
            if verdict.startswith("holds"):
                held.append(label)
            if verdict.startswith(("holds", "sign only")):
                signed.append(label)
        measured = [label for label, _ in labelled if not str(row[f"{label} verdict"]).startswith("n/a")]
        if not measured:
            verdicts = {str(row[f"{label} verdict"]) for label, _ in labelled}
            status = REFERENCE_ZERO if REFERENCE_ZERO in verdicts else NOT_IN_RUN
        elif held and len(held) == len(measured):
            status = "reproduced"
        elif held:
            status = "reproduced only under " + _grouped(held)
        elif signed:
            status = "sign only"
        else:
            status = "not reproduced"
        row["status"] = status
        rows.append(row)
    return pd.DataFrame(rows)


def cell_text(value: Any, verdict: Any) -> str:
    """One group's cell, always text: ``+91.5 % (holds)``, or the verdict alone when nothing was measured (n/a);
    a missing verdict (an empty CSV cell) or one without a number reads :data:`NOT_IN_RUN`."""
    if not isinstance(verdict, str) or not verdict.strip() or verdict.strip().lower() in ("n/a", "nan"):
        return NOT_IN_RUN
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = float("nan")
    return verdict if (number != number or verdict.startswith("n/a")) else f"{number:+.1f} % ({verdict})"


def status_text(status: Any) -> str:
    """A claim's status as text (an empty CSV cell reads :data:`NOT_IN_RUN`)."""
    return status if isinstance(status, str) and status.strip() and status.strip().lower() != "nan" else NOT_IN_RUN


def read_reproduction(path: Any) -> pd.DataFrame:
    """``reproduction.csv`` read back as written: the ``[%]`` columns as numbers (empty: NaN), every other
    column as text (pandas' defaults would turn a verdict such as "n/a" into a float NaN)."""
    head = pd.read_csv(path, nrows=0)
    numeric = [c for c in head.columns if c.endswith(" [%]")]
    table = pd.read_csv(path, keep_default_na=False, dtype={c: str for c in head.columns if c not in numeric},
                        na_values={c: [""] for c in numeric})
    for c in numeric:
        table[c] = pd.to_numeric(table[c], errors="coerce")
    return table


def reproduction_markdown(repro: pd.DataFrame) -> str:
    """The table as Markdown: one row per claim, one column per group ("value % (verdict)"), the status."""
    labels = [c[:-4] for c in repro.columns if c.endswith(" [%]")]
    head = "| claim | " + " | ".join(labels) + " | status |"
    lines = [head, "|" + "---|" * (len(labels) + 2)]
    for _, r in repro.iterrows():
        cells = [cell_text(r[f"{lab} [%]"], r[f"{lab} verdict"]) for lab in labels]
        lines.append(f"| {r['paper']} | " + " | ".join(cells) + f" | {status_text(r['status'])} |")
    return "\n".join(lines) + "\n"
