"""The paper's closed-loop metrics, computed from a run's recordings.

CAHSOR (Pokhrel et al., RA-L 2024), Sec. IV-A and Table 1:
  sliding    |the ground velocity on the vehicle's y axis| (left), at the rear-axle centre (the
             point where an Ackermann vehicle that does not slide has no lateral velocity), m/s:
             the simulator's own value (MuJoCo's velocity of the rear-axle site), instantaneous
             (the paper averages only roll and bumpiness);
  roll       |angular acceleration about x| from the gyroscope, averaged over 0.1 s, rad/s^2;
  bumpiness  |jerk along z| from the accelerometer, averaged over 0.1 s, m/s^3.
"Averaged over 0.1 s" is the statistic the dataset's labels use (models/features labels.hpp,
mean_abs_rate): at each sample t the mean, over the samples i with t_i in (t - 0.1, t] and a
predecessor in the same segment, of |x_i - x_(i-1)| / (t_i - t_(i-1)) (20 samples at 200 Hz;
times in whole nanoseconds, so the window's edge is exact). A reset (the simulator put a
rolled-over vehicle back) starts a new segment: its jump is not a jerk.
Speed is the forward speed |v_x| (body frame, the odometry's). Table 1's columns: top speed =
the maximum speed; average speed = the mean speed of each loop,
mean +- standard deviation over the loops; average bumpiness = the mean bumpiness (+- std over
loops); maximum sliding and maximum roll = the maxima over all loops. The signals are the
simulator's truth (true gyroscope and accelerometer, true velocity), evaluated at 200 Hz.
The paper's summary figure: instability reduction = the mean of the relative reductions of
average bumpiness, maximum sliding and maximum roll against vanilla 4.8 m/s MPPI; speed loss =
the relative reduction of average speed (62 % = mean(51, 44, 91) %, 8.6 % = 1 - 3.92 / 4.29).
"""
import math

import numpy as np

WINDOW_S = 0.1            # the paper's averaging window
ROLLOVER_RAD = 1.0        # |roll| or |pitch| beyond this: rolled over (hunter-sim's own test)
UPRIGHT_S = 1.0           # a rollover ends after this long upright
PERCENTILES = (95, 99)
TERRAINS = ("pavement", "grass", "rocks", "gravel", "mud")
METRICS = ("sliding", "roll", "bumpiness")


def segments(reset):
    """Segment number per sample: +1 at every sample flagged reset (the vehicle was carried)."""
    return np.cumsum(np.asarray(reset, dtype=bool).astype(np.int64))


def mean_abs_rate(t, x, seg=None, window=WINDOW_S):
    """Per sample: the mean of |dx/dt| over the samples in (t - window, t] whose predecessor is in
    the same segment; 0 where there is none (a segment's first sample). t in seconds, compared
    in whole nanoseconds so that a sample exactly `window` earlier is outside."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    n = len(t)
    tn = np.round(t * 1e9).astype(np.int64)
    if seg is None:
        seg = np.zeros(n, dtype=np.int64)
    rate = np.zeros(n)
    valid = np.zeros(n, dtype=bool)
    if n > 1:
        dt = np.diff(tn) / 1e9
        ok = (dt > 0) & (seg[1:] == seg[:-1])
        rate[1:][ok] = np.abs(np.diff(x))[ok] / dt[ok]
        valid[1:] = ok
    csum = np.concatenate([[0.0], np.cumsum(rate)])
    ccnt = np.concatenate([[0], np.cumsum(valid)])
    lo = np.searchsorted(tn, tn - int(round(window * 1e9)), side="right")
    # A new segment's window starts with it (seg is non-decreasing: segments() counts resets).
    lo = np.maximum(lo, np.searchsorted(seg, seg, side="left"))
    hi = np.arange(n) + 1
    cnt = ccnt[hi] - ccnt[lo]
    out = np.zeros(n)
    m = cnt > 0
    out[m] = (csum[hi] - csum[lo])[m] / cnt[m]
    return out


def per_sample(truth):
    """The paper's three metrics and the speed at every truth sample. `truth`: dict of arrays
    t (s), vx (forward body velocity, m/s), sliding (|rear-axle lateral velocity|), gx (true gyro x,
    rad/s), az (true specific force z, m/s^2), reset (see recording.load_truth)."""
    seg = segments(truth["reset"])
    return {
        # the forward speed, as the vehicle's odometry reports it: the ground speed would count
        # the lateral slide twice and a tumbling chassis as driving (world 903: 5.2 m/s while
        # rolled over at 4.1 m/s forward)
        "speed": np.abs(np.asarray(truth["vx"], dtype=float)),
        "sliding": np.abs(np.asarray(truth["sliding"], dtype=float)),
        "roll": mean_abs_rate(truth["t"], truth["gx"], seg),
        "bumpiness": mean_abs_rate(truth["t"], truth["az"], seg),
    }


def laps(t, x, y, waypoints, radius, first_target=1):
    """Loops of a waypoint course: the vehicle starts at waypoint 0 and drives 1, 2, ..., n-1, 0
    in order (the scripted human and the planner switch targets inside `radius`). Returns
    (arrivals, boundaries): every arrival (time, waypoint index) in order, and the times at
    which a loop ends (each arrival at waypoint 0); loop k spans boundaries[k-1]..boundaries[k]
    (loop 1 from t[0])."""
    n = len(waypoints)
    target = first_target % n
    arrivals, ends = [], []
    wp = np.asarray(waypoints, dtype=float)
    for ti, xi, yi in zip(t, x, y):
        if math.hypot(wp[target][0] - xi, wp[target][1] - yi) < radius:
            arrivals.append((float(ti), target))
            if target == 0:
                ends.append(float(ti))
            target = (target + 1) % n
    return arrivals, ends


def rollovers(roll, pitch, t, threshold=ROLLOVER_RAD, upright_s=UPRIGHT_S):
    """Times at which the vehicle rolled over: |roll| or |pitch| beyond the threshold, a new
    event only after it was upright again for upright_s."""
    out = []
    over = (np.abs(roll) > threshold) | (np.abs(pitch) > threshold)
    rolled, upright_since = False, None
    for ti, o in zip(t, over):
        if o:
            if not rolled:
                out.append(float(ti))
            rolled, upright_since = True, None
        elif rolled:
            upright_since = ti if upright_since is None else upright_since
            if ti - upright_since >= upright_s:
                rolled = False
    return out


def stats(x):
    """max, mean and the percentiles of a sample (None when empty)."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return None
    d = {"max": float(x.max()), "mean": float(x.mean())}
    for p in PERCENTILES:
        d["p%d" % p] = float(np.percentile(x, p))
    return d


def mean_std(values):
    """(mean, sample standard deviation) of per-loop values; std None with fewer than 2."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        return None, None
    return float(v.mean()), (float(v.std(ddof=1)) if v.size > 1 else None)


def table1(ps, mask, loop_masks):
    """Table 1's columns (and percentiles) over the samples in `mask`; per-loop means of speed
    and bumpiness over `loop_masks`."""
    speed_loops = [float(ps["speed"][m].mean()) for m in loop_masks if m.any()]
    bump_loops = [float(ps["bumpiness"][m].mean()) for m in loop_masks if m.any()]
    avg_v, std_v = mean_std(speed_loops) if speed_loops else (float(ps["speed"][mask].mean()), None)
    avg_b, std_b = mean_std(bump_loops) if bump_loops else (float(ps["bumpiness"][mask].mean()), None)
    return {
        "top_speed_mps": float(ps["speed"][mask].max()),
        "avg_speed_mps": avg_v, "avg_speed_std_mps": std_v,
        "avg_bumpiness": avg_b, "avg_bumpiness_std": std_b,
        "max_sliding_mps": float(ps["sliding"][mask].max()),
        "max_roll": float(ps["roll"][mask].max()),
        "loop_avg_speed_mps": speed_loops,
        "loop_avg_bumpiness": bump_loops,
        "speed": stats(ps["speed"][mask]),
        "sliding": stats(ps["sliding"][mask]),
        "roll": stats(ps["roll"][mask]),
        "bumpiness": stats(ps["bumpiness"][mask]),
    }


def per_terrain(ps, terrain, mask, dt):
    out = {}
    for typ in TERRAINS:
        m = mask & (terrain == typ)
        if not m.any():
            continue
        e = {"seconds": float(m.sum() * dt), "mean_speed_mps": float(ps["speed"][m].mean()),
             "top_speed_mps": float(ps["speed"][m].max())}
        for k in METRICS:
            e[k] = stats(ps[k][m])
        out[typ] = e
    return out


def relative_reduction(base, value):
    return (base - value) / base if base else None


def paper_summary(method, vanilla):
    """The paper's headline figure of `method` against `vanilla` (both table1 dicts):
    instability reduction (mean of the relative reductions of average bumpiness, maximum
    sliding, maximum roll) and speed loss (relative reduction of average speed)."""
    parts = {
        "avg_bumpiness": relative_reduction(vanilla["avg_bumpiness"], method["avg_bumpiness"]),
        "max_sliding": relative_reduction(vanilla["max_sliding_mps"], method["max_sliding_mps"]),
        "max_roll": relative_reduction(vanilla["max_roll"], method["max_roll"]),
    }
    vals = [v for v in parts.values() if v is not None]
    return {"instability_reduction": float(np.mean(vals)) if len(vals) == 3 else None,
            "parts": parts,
            "speed_loss": relative_reduction(vanilla["avg_speed_mps"], method["avg_speed_mps"])}


# The paper's Table 1 (real robot), for the results page.
PAPER_TABLE1 = {
    "mppi-4.8-cahsor": (4.60, 3.92, 0.12, 0.054, 0.007, 0.62, 0.11),
    "mppi-4.8": (4.80, 4.29, 0.10, 0.110, 0.007, 1.11, 1.20),
    "mppi-4.8-sterling": (4.75, 3.98, 0.08, 0.075, 0.004, 0.83, 0.98),
    "mppi-4.8-e2e": (4.72, 4.23, 0.05, 0.106, 0.003, 0.91, 1.17),
    "mppi-3.0": (2.75, 2.45, 0.02, 0.065, 0.010, 0.69, 0.12),
    "mppi-3.0-cahsor": (2.73, 2.38, 0.07, 0.052, 0.003, 0.60, 0.05),
}


def paper_row(name):
    top, v, vs, b, bs, s, r = PAPER_TABLE1[name]
    return {"top_speed_mps": top, "avg_speed_mps": v, "avg_speed_std_mps": vs,
            "avg_bumpiness": b, "avg_bumpiness_std": bs, "max_sliding_mps": s, "max_roll": r}


# ---- shared control: how much the driver was overruled
INTERVENE_SPEED_MPS = 0.25   # |v_out - v_H| beyond this ...
INTERVENE_STEER_RAD = 0.05   # ... or |delta_out - delta_H| beyond this: the command was changed
INTERVENE_MIN_S = 0.1        # an intervention lasts at least this long
MAX_SPEED_MPS = 4.8          # normalisation of |u - u_H| (the vehicle's limits)
MAX_STEER_RAD = 0.4


def interventions(t, hv, hs, ov, os_, engaged):
    """Episodes in which the command sent differed from the human's beyond the thresholds, while
    engaged; returns count, time share and the mean deviations over the engaged ticks."""
    t = np.asarray(t, dtype=float)
    eng = np.asarray(engaged, dtype=bool)
    dv = np.abs(np.asarray(ov) - np.asarray(hv))
    ds = np.abs(np.asarray(os_) - np.asarray(hs))
    changed = eng & ((dv > INTERVENE_SPEED_MPS) | (ds > INTERVENE_STEER_RAD))
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.02
    count, run = 0, 0
    for c in changed:
        run = run + 1 if c else 0
        if run == max(1, int(round(INTERVENE_MIN_S / dt))):
            count += 1
    n = int(eng.sum())
    norm = np.hypot(dv / MAX_SPEED_MPS, ds / MAX_STEER_RAD)
    return {
        "count": count,
        "per_minute": count / (n * dt / 60.0) if n else None,
        "time_share": float(changed.sum()) / n if n else None,
        "mean_abs_du_speed_mps": float(dv[eng].mean()) if n else None,
        "mean_abs_du_steer_rad": float(ds[eng].mean()) if n else None,
        "mean_abs_du_normalised": float(norm[eng].mean()) if n else None,
        "engaged_ticks": n,
    }


def time_shares(labels):
    """Share of the ticks per label (the binding constraint, or 'none')."""
    labels = list(labels)
    if not labels:
        return None
    out = {}
    for lab in labels:
        out[lab] = out.get(lab, 0) + 1
    return {k: v / len(labels) for k, v in sorted(out.items(), key=lambda kv: -kv[1])}
