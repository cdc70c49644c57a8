"""The methods of the experiments: a name -> the daemon's configuration overrides (--set on top
of config/sim.yaml), the simulator's scripted driver, and what the method needs.

Config keys follow the names agreed between the branches of issue 14 (see the team plan and
daemon/include/cahsor/daemon/topics.hpp): `filter.enabled` (false = envelope only),
`model.weights` (the .cahw file), `planner.*` and `waypoints` (the MPPI planner), `autonomy.*`
(engagement). A method whose key the daemon does not know is refused by `cahsord --check`
before any simulation runs, and is reported "not run: <the daemon's own message>"; a weight file
that does not exist is reported the same way. Nothing is substituted.

Every method drives at the vehicle's own limit (limits.max_speed_fwd_mps = 4.8, the Hunter SE's
top speed; config/sim.yaml's 3.0 is the demo's envelope): the 3.0 m/s methods limit the planner,
as the paper's slow MPPI does, not the envelope.
"""
import os

from . import lcmlog

ROOT = lcmlog.ROOT
TRON = "models/weights/cahsor_tron.cahw"
# Weight files of the baselines of Table 1: tools/train-all exports E2E VS (variant
# end-to-end-vs); STERLING V would need a vision-only representation the format does not have.
STERLING_V = "models/weights/cahsor_sterling_v.cahw"
E2E_VS = "models/weights/cahsor_e2e_vs.cahw"
VEHICLE_LIMIT = ["limits.max_speed_fwd_mps=4.8"]


class Method:
    def __init__(self, name, kind, title, sets=(), optional_sets=(), weights=None, faults=(),
                 planner_speed=None, planner_model=None, needs=""):
        self.name = name
        self.kind = kind              # "shared" (the scripted human) or "autonomous" (MPPI)
        self.title = title
        self.sets = list(VEHICLE_LIMIT) + list(sets)
        # Keys applied only when the daemon knows them: `filter.enabled=false` on a daemon that
        # has no learned filter at all is what it does anyway (the run says which).
        self.optional_sets = list(optional_sets)
        self.weights = weights
        self.faults = list(faults)    # (kind, target, start as a fraction of the drive)
        self.planner_speed = planner_speed
        self.planner_model = planner_model
        self.needs = needs

    def daemon_sets(self, course=None):
        s = list(self.sets)
        if self.weights:
            s.append("model.weights=" + os.path.join(ROOT, self.weights))
        if self.kind == "autonomous":
            s += autonomous_sets(self, course)
        return s

    def sim_faults(self, start_s, drive_s, cap_s):
        """hunter-sim --fault specs: each from start_s + its fraction of the expected drive
        (drive_s) to the end of the run (cap_s)."""
        return ["%s:%s:%.1f:%.1f" % (kind, target, start_s + a * drive_s, cap_s + 1.0)
                for kind, target, a in self.faults]


def autonomous_sets(m, course):
    """The planner (issue14-planner: planner.*, waypoints) in a loop over the course's GPS
    waypoints, cahsor mode (the learned VS heads gate every rollout step) or vanilla, at the
    method's top speed; autonomy engaged by the RC's SWD (issue14-gate: autonomy.*)."""
    s = ["planner.enabled=true", "planner.loop=true",
         "planner.mode=%s" % ("vanilla" if m.planner_model is None else "cahsor"),
         "planner.max_speed_mps=%.1f" % m.planner_speed, "autonomy.enabled=true"]
    if course is not None:
        s.append("waypoints=[%s]" % ", ".join("{lat_deg: %.9f, lon_deg: %.9f}" % (lat, lon)
                                              for lat, lon in course["waypoints_lla"]))
    return s


CAMERA = ["camera.enabled=true"]
CAHSOR_SC = CAMERA + ["filter.enabled=true"]

METHODS = [
    # ---- Table 1: autonomous MPPI on the loop6 course
    Method("mppi-4.8-cahsor", "autonomous", "4.8 m/s MPPI + CAHSOR (TRON VS)", CAMERA,
           weights=TRON, planner_speed=4.8, planner_model="tron_vs"),
    Method("mppi-4.8", "autonomous", "4.8 m/s MPPI (vanilla)", CAMERA, planner_speed=4.8),
    Method("mppi-4.8-sterling", "autonomous", "4.8 m/s MPPI + STERLING (V)", CAMERA,
           weights=STERLING_V, planner_speed=4.8, planner_model="sterling_v",
           needs="a STERLING V weight file (the weight format has no vision-only representation)"),
    Method("mppi-4.8-e2e", "autonomous",
           "4.8 m/s MPPI + end-to-end VS model (stands in for Lee et al.)", CAMERA,
           weights=E2E_VS, planner_speed=4.8, planner_model="e2e_vs"),
    Method("mppi-3.0", "autonomous", "3.0 m/s MPPI (vanilla)", CAMERA, planner_speed=3.0),
    Method("mppi-3.0-cahsor", "autonomous", "3.0 m/s MPPI + CAHSOR (TRON VS)", CAMERA,
           weights=TRON, planner_speed=3.0, planner_model="tron_vs"),
    # ---- shared control: the scripted aggressive human on the world's loop
    Method("sc-envelope", "shared", "human + envelope only", optional_sets=["filter.enabled=false"]),
    Method("sc-cahsor", "shared", "human + CAHSOR (VSI)", CAHSOR_SC, weights=TRON),
    Method("sc-cahsor-camera-lost", "shared", "human + CAHSOR, camera lost mid-run (I only)",
           CAHSOR_SC, weights=TRON, faults=[("unplug", "camera", 0.4)]),
    Method("sc-cahsor-imu-lost", "shared", "human + CAHSOR, IMU lost mid-run (VS only)",
           CAHSOR_SC + ["imu.required=false"], weights=TRON, faults=[("unplug", "imu", 0.4)]),
]
BY_NAME = {m.name: m for m in METHODS}
TABLE1 = [m.name for m in METHODS if m.kind == "autonomous"]
SHARED = [m.name for m in METHODS if m.kind == "shared"]
VANILLA = "mppi-4.8"
