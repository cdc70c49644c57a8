"""The variants of the study (the paper's Table 2 and the sanity baselines), in the order the
results page lists them."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Variant:
    name: str        # also the file name of its outputs
    group: str       # end-to-end | sterling | tron | baseline
    rep: str | None  # representation the heads see (models.REPS), None for baselines
    label: str       # column heading on the results page
    paper: dict | None = None  # Table 2's test MSE: roll, sliding, bumpiness, combined


def _p(roll, sliding, bump, combined):
    return {"roll": roll, "sliding": sliding, "bumpiness": bump, "combined": combined}


VARIANTS = [
    Variant("e2e-v", "end-to-end", "V", "E2E V", _p(0.32, 0.69, 0.24, 0.72)),
    Variant("e2e-i", "end-to-end", "I", "E2E I", _p(0.10, 0.61, 0.05, 0.24)),
    Variant("e2e-vi", "end-to-end", "VI", "E2E VI", _p(0.07, 0.54, 0.04, 0.21)),
    Variant("e2e-vs", "end-to-end", "VS", "E2E VS", _p(0.23, 0.46, 0.17, 0.30)),
    Variant("e2e-is", "end-to-end", "IS", "E2E IS", _p(0.11, 0.45, 0.06, 0.21)),
    Variant("e2e-vsi", "end-to-end", "VSI", "E2E VSI", _p(0.09, 0.42, 0.05, 0.18)),
    Variant("sterling-v", "sterling", "V", "STERLING V", _p(0.27, 0.62, 0.17, 0.36)),
    Variant("sterling-vi", "sterling", "VI", "STERLING VI", _p(0.05, 0.47, 0.04, 0.18)),
    Variant("tron-i", "tron", "I", "TRON I", _p(0.03, 0.44, 0.02, 0.15)),
    Variant("tron-vs", "tron", "VS", "TRON VS", _p(0.08, 0.35, 0.06, 0.16)),
    Variant("tron-vsi", "tron", "VSI", "TRON VSI", _p(0.02, 0.29, 0.02, 0.10)),
    Variant("persistence", "baseline", None, "persistence"),
    Variant("commands", "baseline", None, "commands only"),
    Variant("oracle", "baseline", None, "terrain oracle + cmd"),
]
BY_NAME = {v.name: v for v in VARIANTS}


def select(spec: str) -> list[Variant]:
    """'all' or a comma-separated list of names, in the canonical order."""
    if spec == "all":
        return list(VARIANTS)
    names = [s.strip() for s in spec.split(",") if s.strip()]
    unknown = [n for n in names if n not in BY_NAME]
    if unknown:
        raise ValueError(f"unknown variant(s) {unknown}; known: {[v.name for v in VARIANTS]}")
    return [v for v in VARIANTS if v.name in names]
