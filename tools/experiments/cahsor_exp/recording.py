"""One run's recordings -> arrays -> the run's metrics.

A run directory (tools/demo/session.sh) holds
  sim.lcmlog        hunter-sim's own recording (--log): CAHSOR_SIM_TRUTH at 200 Hz, every tick,
                    lossless (written by the simulator, not received over UDP); simulated time
                    t = t_ns / 1e9 - 1000 (tools/sim recorder.hpp sim_mono_ns)
  telemetry.lcmlog  lcm-logger's recording of the daemon's CAHSOR_* channels: CAHSOR_CMD
                    (filtered_command_t, every control tick), CAHSOR_HUMAN_CMD, CAHSOR_SUPERVISOR,
                    CAHSOR_FILTER (filter_decision_t, once the learned filter publishes it)
The two clocks meet at the RC channel: hunter-sim sends 0x241 every 20 ms from its t = 0 and
the daemon numbers each one it receives (human_command_t.seq, t_ns on CLOCK_MONOTONIC), so the
simulator's t = 0 on the daemon's clock is min(t_ns - seq x 20 ms) (the smallest reception
delay).
"""
import numpy as np

from . import lcmlog, metrics

# Bump when what analyse() computes changes: the report analyses older results again from their
# recordings (the recordings are the data; result.json is derived).
ANALYSIS_VERSION = 5
SIM_EPOCH_S = 1000.0       # tools/sim recorder.hpp: sim_mono_ns(t) = (t + 1000 s) in ns
RC_PERIOD_S = 0.02         # hunter-sim's 0x241 period
SETTLE_S = 1.0             # the spawn landing and the deadman press (t < 1.3 s) are not the drive
ENGAGED_STATES = (3, 4)    # supervisor_state_t ACTIVE, DEGRADED
STOP_STATES = {5: "controlled_stop", 6: "fault"}  # supervisor_state_t CONTROLLED_STOP, FAULT
CLAMP_NAMES = {1: "speed", 2: "speed_cap", 3: "accel", 4: "jerk", 5: "steer", 6: "steer_rate",
               7: "not_finite", 8: "bad_period"}


def load_truth(path):
    """CAHSOR_SIM_TRUTH of a hunter-sim recording as arrays (sorted by time)."""
    ev = lcmlog.read(path, ["CAHSOR_SIM_TRUTH"])["CAHSOR_SIM_TRUTH"]
    if not ev:
        raise ValueError("%s: no CAHSOR_SIM_TRUTH (not a hunter-sim --log recording?)" % path)
    ms = [m for _, m in ev]
    d = {
        "t": np.array([m.t_ns for m in ms], dtype=np.int64) / 1e9 - SIM_EPOCH_S,
        "x": np.array([m.pos_enu_m[0] for m in ms]), "y": np.array([m.pos_enu_m[1] for m in ms]),
        "roll_angle": np.array([m.rpy_rad[0] for m in ms]),
        "pitch_angle": np.array([m.rpy_rad[1] for m in ms]),
        "yaw": np.array([m.rpy_rad[2] for m in ms]),
        "vx": np.array([m.vel_body_mps[0] for m in ms]),
        "vy": np.array([m.vel_body_mps[1] for m in ms]),
        "gx": np.array([m.gyro_radps[0] for m in ms]),
        "az": np.array([m.accel_mps2[2] for m in ms]),
        "sliding": np.array([m.sliding_mps for m in ms]),
        "sim_roll": np.array([m.roll_metric for m in ms]),
        "sim_bumpiness": np.array([m.bumpiness for m in ms]),
        "terrain": np.array([m.terrain for m in ms]),
        "reset": np.array([bool(m.reset) for m in ms]),
        "wheels": np.array([m.wheels_on_ground for m in ms]),
        "world_set": ms[0].world_set, "world_seed": int(ms[0].world_seed),
    }
    order = np.argsort(d["t"], kind="stable")
    for k, v in d.items():
        if isinstance(v, np.ndarray):
            d[k] = v[order]
    return d


def sim_zero_on_daemon_clock(human):
    """The simulator's t = 0 in the daemon's CLOCK_MONOTONIC seconds, from CAHSOR_HUMAN_CMD."""
    if not human:
        raise ValueError("no CAHSOR_HUMAN_CMD in the daemon's recording: the daemon never heard "
                         "the RC (0x241)")
    return min(m.t_ns / 1e9 - m.seq * RC_PERIOD_S for _, m in human)


def _code_name(msg, field, prefix):
    """The name of an int field's value from the type's constants PREFIX_*, lower case."""
    v = getattr(msg, field)
    if isinstance(v, (bytes, str)):
        return v.decode() if isinstance(v, bytes) else v
    names = [k for k in dir(type(msg)) if k.startswith(prefix + "_") and getattr(type(msg), k) == v]
    return names[0][len(prefix) + 1:].lower() if names else str(v)


def binding_label(msg):
    """The binding constraint of one filter_decision_t, as a name (`binding`: BINDING_*)."""
    fields = [f for f in msg.__slots__ if "binding" in f]
    return _code_name(msg, fields[0], "BINDING") if fields else "unknown"


def outcome_label(msg):
    """What the filter did this tick (`outcome`: OUTCOME_*), or None without the field."""
    return _code_name(msg, "outcome", "OUTCOME") if "outcome" in msg.__slots__ else None


def load_daemon(path):
    """The daemon's control ticks (CAHSOR_CMD), human commands, supervisor states and filter
    decisions, times on the daemon's clock (s)."""
    ev = lcmlog.read(path, ["CAHSOR_CMD", "CAHSOR_HUMAN_CMD", "CAHSOR_SUPERVISOR", "CAHSOR_FILTER"])
    cmd = [m for _, m in ev["CAHSOR_CMD"]]
    d = {
        "human": ev["CAHSOR_HUMAN_CMD"],
        "cmd_t": np.array([m.t_ns for m in cmd], dtype=np.int64) / 1e9,
        "state": np.array([m.state for m in cmd], dtype=np.int64),
        "filter_name": sorted({m.filter_name for m in cmd}),
        "hv": np.array([m.human_speed_mps for m in cmd]),
        "hs": np.array([m.human_steering_rad for m in cmd]),
        "fv": np.array([m.filter_speed_mps for m in cmd]),
        "fs": np.array([m.filter_steering_rad for m in cmd]),
        "ov": np.array([m.out_speed_mps for m in cmd]),
        "os": np.array([m.out_steering_rad for m in cmd]),
        "sent": np.array([bool(m.frame_sent) for m in cmd]),
        "cap": np.array([m.speed_cap_mps for m in cmd]),
        "clamp_mask": np.array([m.clamp_mask for m in cmd], dtype=np.int64),
        "sup": [(m.t_ns / 1e9, m.state, m.representation, m.reason.text) for _, m in
                ev["CAHSOR_SUPERVISOR"]],
        # (time, binding, outcome) of every decision the filter made (not-run ticks left out)
        "filter": [(m.t_ns / 1e9 if hasattr(m, "t_ns") else ts / 1e6, binding_label(m),
                    outcome_label(m)) for ts, m in ev["CAHSOR_FILTER"]
                   if outcome_label(m) != "not_run"],
        "filter_channel_seen": bool(ev["CAHSOR_FILTER"]),
    }
    return d


def stops(sup, t0, t_end):
    """Every entry into a controlled stop or a fault during the run (the session's stop of the
    daemon after the run is not part of it): time, state and the supervisor's reason. A stop
    nobody asked for (a late 0x221, a stalled thread) says the run measured the machine too."""
    out = []
    for prev, cur in zip(sup[:-1], sup[1:]):
        if cur[1] in STOP_STATES and prev[1] != cur[1] and 0 <= cur[0] - t0 <= t_end:
            out.append({"t_s": round(cur[0] - t0, 2), "state": STOP_STATES[cur[1]], "why": cur[3]})
    return out


def analyse(truth, daemon, course, laps_wanted=None, lap_radius=3.0):
    """Every metric of one run. `course`: worlds.course(). Returns a JSON-able dict and the
    time series the plots need."""
    t = truth["t"]
    ps = metrics.per_sample(truth)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.005
    arrivals, ends = metrics.laps(t, truth["x"], truth["y"], course["waypoints"], lap_radius)
    settled = t >= SETTLE_S
    if ends:
        t_end = ends[-1]
        bounds = [SETTLE_S] + ends
        loop_masks = [(t >= a) & (t < b) for a, b in zip(bounds[:-1], bounds[1:])]
        window = settled & (t < t_end)
        window_note = "%d complete loop(s), t %.1f..%.1f s" % (len(ends), SETTLE_S, t_end)
    else:
        loop_masks = []
        window = settled
        window_note = ("no complete loop: the whole run after %.1f s (t up to %.1f s)"
                       % (SETTLE_S, float(t[-1])))
    res = {
        "analysis_version": ANALYSIS_VERSION,
        "window": window_note,
        "loops_completed": len(ends),
        "loops_wanted": laps_wanted,
        "lap_times_s": [float(b - a) for a, b in zip(([SETTLE_S] + ends)[:-1], ends)],
        "waypoint_arrivals": len(arrivals),
        "duration_s": float(t[-1]),
        "resets": int(truth["reset"].sum()),
        "rollovers": len(metrics.rollovers(truth["roll_angle"], truth["pitch_angle"], t)),
        "table1": metrics.table1(ps, window, loop_masks),
        "per_terrain": metrics.per_terrain(ps, truth["terrain"], window, dt),
        # The simulator's own running roll and bumpiness on the same samples: a check of the
        # definitions here. They differ where its floating-point clock puts the sample at
        # exactly t - 0.1 s inside its window (21 samples instead of 20).
        "sim_metric_check": {
            k: {"median_abs_diff": float(np.median(np.abs(ps[k] - truth["sim_" + k])[window])),
                "p99_abs_diff": float(np.percentile(np.abs(ps[k] - truth["sim_" + k])[window], 99))}
            for k in ("roll", "bumpiness")},
    }
    series = {"t": t, "x": truth["x"], "y": truth["y"], "terrain": truth["terrain"],
              "window": window, **ps}
    if daemon is not None:
        t0 = sim_zero_on_daemon_clock(daemon["human"])
        ct = daemon["cmd_t"] - t0
        in_run = (ct >= 0) & (ct <= t[-1])
        eng = np.isin(daemon["state"], ENGAGED_STATES) & in_run
        res["daemon"] = {
            "filter_name": daemon["filter_name"],
            "control_ticks": int(in_run.sum()),
            "engaged_s": float(eng.sum() * 0.02),
            "interventions": metrics.interventions(ct, daemon["hv"], daemon["hs"], daemon["ov"],
                                                   daemon["os"], eng),
            "filter_stage": metrics.interventions(ct, daemon["hv"], daemon["hs"], daemon["fv"],
                                                  daemon["fs"], eng),
            "envelope_clamp_share": {
                name: float(((daemon["clamp_mask"] >> code) & 1)[eng].mean()) if eng.any() else None
                for code, name in CLAMP_NAMES.items()},
            "supervisor_changes": sum(1 for a, b in zip(daemon["sup"][:-1], daemon["sup"][1:])
                                      if a[1] != b[1] and 0 <= b[0] - t0 <= t[-1]),
            "stops": stops(daemon["sup"], t0, float(t[-1])),
        }
        if daemon["filter_channel_seen"]:
            run = [(lab, out) for ft, lab, out in daemon["filter"] if 0 <= ft - t0 <= t[-1]]
            res["daemon"]["binding_share"] = metrics.time_shares(lab for lab, _ in run)
            res["daemon"]["filter_outcome_share"] = metrics.time_shares(
                o for _, o in run if o is not None)
        else:
            res["daemon"]["binding_share"] = None  # n/a: no CAHSOR_FILTER in the recording
            res["daemon"]["filter_outcome_share"] = None
        series.update({"cmd_t": ct[in_run], "hv": daemon["hv"][in_run], "ov": daemon["ov"][in_run],
                       "state": daemon["state"][in_run],
                       "clamp_mask": daemon["clamp_mask"][in_run],
                       "filter": [(ft - t0, lab) for ft, lab, _ in daemon["filter"]]})
    return res, series
