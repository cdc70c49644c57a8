"""The weight file's metadata (models/FORMAT.md §3.8-§3.9): novelty statistics of each
representation, label statistics and default thresholds, and the provenance keys.

The trainer calls fit_novelty() on the representations of its training data (and, better, a
held-out calibration set for the quantiles) and label_statistics() on the training labels, and
puts the results with its provenance into the metadata dict that export.export() writes:

    meta = {
        "variant": "tron",                      # what the file holds (FORMAT.md §1.5)
        "head_sets": ["vs", "i", "vsi"],        # head sets trained for this variant
        "command_period_s": 0.02,               # spacing of the command history
        "training": {"git_commit": ..., "data_manifest_sha256": ..., "seeds": {...}, "metrics": {...}},
        "quantile_levels": QUANTILE_LEVELS,
        "labels": label_statistics(labels, QUANTILE_LEVELS),
        "novelty": {"vs": fit_novelty(psi_vs), "i": fit_novelty(psi_i), "vsi": fit_novelty(psi_vsi)},
    }

numpy only; everything is computed in float64 and stored as float32.
"""

from __future__ import annotations

import re

import numpy as np

QUANTILE_LEVELS = (0.5, 0.9, 0.95, 0.99, 0.999)
NOVELTY_RANK = 64
REP_KINDS = {"vs": 512, "i": 512, "vsi": 1024}  # representation kind -> width
HEAD_SETS = ("vs", "i", "vsi")
LABEL_DEFAULT_LEVEL = 0.95
NOVELTY_DEFAULT_LEVEL = 0.99
MIN_VARIANCE = 1e-12  # FORMAT.md §3.8: the score divides by these
COMMAND_PERIOD_S = 0.02  # the daemon's 50 Hz control tick: the history is the last 3 frames sent
RANDOM_VARIANT = "random"
_VARIANT_RE = re.compile(r"^[a-z0-9][a-z0-9._-]{0,63}$")
TRAINING_KEYS = {"git_commit": str, "data_manifest_sha256": str, "seeds": dict, "metrics": dict}
NOVELTY_FIELDS = ("mean", "components", "variances", "residual_variances", "quantiles",
                  "default_threshold")


def novelty_distance(stats: dict, psi: np.ndarray) -> np.ndarray:
    """The novelty score of FORMAT.md §3.8 for rows psi [..., R], float64:
    d = ψ − mean, p = C·d (C = components [k][R], orthonormal rows), r = d − Cᵀp,
    score = sqrt(Σ_j p_j² / variances_j + Σ_i r_i² / residual_variances_i)."""
    psi = np.asarray(psi, np.float64)
    mean = np.asarray(stats["mean"], np.float64)
    comp = np.asarray(stats["components"], np.float64)
    d = psi - mean
    p = d @ comp.T
    r = d - p @ comp
    q = (p * p / np.asarray(stats["variances"], np.float64)).sum(-1)
    q = q + (r * r / np.asarray(stats["residual_variances"], np.float64)).sum(-1)
    return np.sqrt(q)


def _quantiles(x: np.ndarray, levels) -> np.ndarray:
    return np.quantile(np.asarray(x, np.float64), np.asarray(levels, np.float64), axis=0)


def _level_index(levels, level: float) -> int:
    for i, lv in enumerate(levels):
        if abs(float(lv) - float(level)) < 1e-12:
            return i
    raise ValueError(f"quantile level {level} is not one of the levels {list(levels)}")


def fit_novelty(reps: np.ndarray, rank: int = NOVELTY_RANK, levels=QUANTILE_LEVELS,
                default_level: float = NOVELTY_DEFAULT_LEVEL, shrinkage: float = 1e-3,
                calibration: np.ndarray | None = None) -> dict:
    """Low-rank + diagonal Gaussian model of representations reps [N][R] (N ≥ 2).

    The top `rank` eigenvectors of the sample covariance keep their variances; the rest of the
    space is scored per coordinate with the variance of the residual after projecting the top
    directions out. Both get the shrinkage floor τ = shrinkage·trace(cov)/R (so a direction that
    never varied in training gives a large but finite score). Quantiles of the score come from
    `calibration` rows when given (held-out data: the training rows' own scores are optimistic),
    otherwise from reps."""
    x = np.asarray(reps, np.float64)
    if x.ndim != 2 or x.shape[0] < 2:
        raise ValueError(f"fit_novelty needs [N >= 2][R] representations, got shape {x.shape}")
    if not np.isfinite(x).all():
        raise ValueError("fit_novelty: representations contain non-finite values")
    n, r = x.shape
    k = min(rank, r)
    mean = x.mean(0)
    xc = x - mean
    cov = xc.T @ xc / (n - 1)
    w, v = np.linalg.eigh(cov)  # ascending
    tau = max(shrinkage * float(np.trace(cov)) / r, 1e-10)
    comp = v[:, ::-1][:, :k].T.copy()  # [k][R], descending variance
    variances = np.clip(w[::-1][:k], 0.0, None) + tau
    resid = xc - (xc @ comp.T) @ comp
    residual_variances = (resid * resid).sum(0) / (n - 1) + tau
    stats = {"mean": mean, "components": comp, "variances": variances,
             "residual_variances": residual_variances}
    cal = x if calibration is None else np.asarray(calibration, np.float64)
    q = _quantiles(novelty_distance(stats, cal), levels)
    stats["quantiles"] = q
    stats["default_threshold"] = np.array([q[_level_index(levels, default_level)]])
    return stats


def label_statistics(labels: np.ndarray, levels=QUANTILE_LEVELS,
                     default_level: float | tuple = LABEL_DEFAULT_LEVEL) -> dict:
    """Quantiles of |label| per head (labels [N][3], order sliding, roll, bumpiness) and the
    default thresholds: the quantile at default_level (one level, or one per head)."""
    y = np.abs(np.asarray(labels, np.float64))
    if y.ndim != 2 or y.shape[1] != 3 or y.shape[0] < 1 or not np.isfinite(y).all():
        raise ValueError(f"label_statistics needs finite [N][3] labels, got shape {y.shape}")
    q = _quantiles(y, levels).T  # [3][Q]
    per_head = default_level if isinstance(default_level, (tuple, list)) else (default_level,) * 3
    thresholds = np.array([q[h, _level_index(levels, per_head[h])] for h in range(3)])
    return {"quantiles": q, "default_thresholds": thresholds}


def synthetic_metadata(seed: int, commit: str = "unknown") -> dict:
    """Structurally valid metadata for random-weight files (variant "random"): novelty statistics
    fitted to synthetic unit-norm representations with a low-rank structure, label statistics of
    synthetic labels. Fitted by the same functions a trainer uses, so they are exercised too."""
    rng = np.random.default_rng(10_000 + seed)

    def reps(width: int, n: int) -> np.ndarray:
        basis = rng.normal(size=(16, width))
        z = rng.normal(size=(n, 16)) @ basis + 0.3 * rng.normal(size=(n, width)) + rng.normal(size=width)
        return z / np.linalg.norm(z, axis=1, keepdims=True)

    vs, i = reps(512, 1500), reps(512, 1500)
    novelty = {"vs": fit_novelty(vs, calibration=reps(512, 500)),
               "i": fit_novelty(i, calibration=reps(512, 500)),
               "vsi": fit_novelty(np.concatenate([vs, i], 1),
                                  calibration=np.concatenate([reps(512, 500), reps(512, 500)], 1))}
    labels = np.abs(rng.normal(size=(5000, 3)) * np.array([0.3, 2.0, 20.0]))
    return {
        "variant": RANDOM_VARIANT,
        "head_sets": list(HEAD_SETS),
        "command_period_s": COMMAND_PERIOD_S,
        "training": {"git_commit": commit, "data_manifest_sha256": "none",
                     "seeds": {"weights": seed, "metadata": 10_000 + seed}, "metrics": {}},
        "quantile_levels": list(QUANTILE_LEVELS),
        "labels": label_statistics(labels),
        "novelty": novelty,
    }


def _f32(a, shape, name: str) -> np.ndarray:
    arr = np.asarray(a, np.float64)
    if arr.shape != shape:
        raise ValueError(f"metadata {name}: shape {arr.shape}, expected {shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"metadata {name} has non-finite values")
    return arr.astype(np.float32)


def metadata_tensors(meta: dict) -> dict[str, np.ndarray]:
    """The metadata tensors of FORMAT.md §3.8-§3.9 in file order, validated like the C++ loader
    validates them (shapes, finiteness, positive variances, increasing levels and quantiles)."""
    validate_json_fields(meta)
    levels = np.asarray(meta["quantile_levels"], np.float64)
    nq = levels.shape[0] if levels.ndim == 1 else -1
    if nq < 1 or not ((levels > 0) & (levels < 1)).all() or (np.diff(levels) <= 0).any():
        raise ValueError(f"metadata quantile_levels must be increasing in (0, 1), got {levels.tolist()}")
    out = {"stats.quantile_levels": _f32(levels, (nq,), "quantile_levels")}
    lab = meta["labels"]
    q = _f32(lab["quantiles"], (3, nq), "labels.quantiles")
    if (q < 0).any() or (np.diff(q.astype(np.float64), axis=1) < 0).any():
        raise ValueError("metadata labels.quantiles must be non-negative and non-decreasing per head")
    out["labels.quantiles"] = q
    thr = _f32(lab["default_thresholds"], (3,), "labels.default_thresholds")
    if (thr <= 0).any():
        raise ValueError("metadata labels.default_thresholds must be > 0")
    out["labels.default_thresholds"] = thr
    for kind, width in REP_KINDS.items():
        s = meta["novelty"][kind]
        p = f"novelty_{kind}"
        comp = np.asarray(s["components"], np.float64)
        k = comp.shape[0] if comp.ndim == 2 else 0
        if not 1 <= k <= width:
            raise ValueError(f"metadata {p}.components: shape {comp.shape}, expected [k][{width}], 1 <= k <= {width}")
        out[f"{p}.mean"] = _f32(s["mean"], (width,), f"{p}.mean")
        out[f"{p}.components"] = _f32(comp, (k, width), f"{p}.components")
        out[f"{p}.variances"] = _f32(s["variances"], (k,), f"{p}.variances")
        out[f"{p}.residual_variances"] = _f32(s["residual_variances"], (width,), f"{p}.residual_variances")
        for field in ("variances", "residual_variances"):
            if (out[f"{p}.{field}"] < np.float32(MIN_VARIANCE)).any():
                raise ValueError(f"metadata {p}.{field} must be >= {MIN_VARIANCE} (variances)")
        out[f"{p}.quantiles"] = _f32(s["quantiles"], (nq,), f"{p}.quantiles")
        if (out[f"{p}.quantiles"] < 0).any() or (np.diff(out[f"{p}.quantiles"]) < 0).any():
            raise ValueError(f"metadata {p}.quantiles must be non-negative and non-decreasing")
        out[f"{p}.default_threshold"] = _f32(s["default_threshold"], (1,), f"{p}.default_threshold")
        if out[f"{p}.default_threshold"][0] <= 0:
            raise ValueError(f"metadata {p}.default_threshold must be > 0")
    return out


def validate_json_fields(meta: dict) -> None:
    """The provenance fields of FORMAT.md §1.5 that the C++ loader requires."""
    variant = meta.get("variant")
    if not isinstance(variant, str) or not _VARIANT_RE.match(variant):
        raise ValueError(f"metadata variant must be 1..64 characters of [a-z0-9._-], got {variant!r}")
    sets = meta.get("head_sets")
    if (not isinstance(sets, list) or not sets or len(set(sets)) != len(sets)
            or any(h not in HEAD_SETS for h in sets)):
        raise ValueError(f"metadata head_sets must be a non-empty list of distinct {HEAD_SETS}, got {sets!r}")
    period = meta.get("command_period_s")
    if not isinstance(period, (int, float)) or not 0 < float(period) < 10:
        raise ValueError(f"metadata command_period_s must be a number in (0, 10) s, got {period!r}")
    training = meta.get("training")
    if not isinstance(training, dict):
        raise ValueError("metadata training must be an object")
    for key, typ in TRAINING_KEYS.items():
        if not isinstance(training.get(key), typ):
            raise ValueError(f"metadata training.{key} must be a {typ.__name__}, got {training.get(key)!r}")


def metadata_from_tensors(tensors: dict[str, np.ndarray], provenance: dict) -> dict:
    """The metadata dict back from a file's tensors and provenance (round trip of export)."""
    levels = tensors["stats.quantile_levels"].astype(np.float64)
    meta = {k: provenance[k] for k in ("variant", "head_sets", "command_period_s", "training")}
    meta["quantile_levels"] = levels.tolist()
    meta["labels"] = {"quantiles": tensors["labels.quantiles"],
                      "default_thresholds": tensors["labels.default_thresholds"]}
    meta["novelty"] = {k: {f: tensors[f"novelty_{k}.{f}"] for f in NOVELTY_FIELDS} for k in REP_KINDS}
    return meta
