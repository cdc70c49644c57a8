"""The worlds of the experiments and the courses driven on them.

A world is (set, seed) of config/sim/worlds.yaml; its layout, start and the scripted human's
waypoint loop come from hunter-sim itself (`hunter-sim world --out DIR` writes world.txt), so
nothing here re-implements the generator. Worlds used for training or model selection
(tools/train/RESULTS.md: train 1-4, val 101-102; the whole train and val sets are refused) are
never driven here.

Courses (all start at waypoint 0, facing waypoint 1):
  loop6      the autonomous course: six GPS waypoints around the world's middle at 60 degree
             steps (the paper's loop of six goals), each the centre of the training-terrain
             cell (pavement, grass, rocks) nearest to its point on an ellipse at 70 % of the
             half extent; the legs between them cross whatever lies there.
  world      the world's own loop (hunter-sim's: the outermost cell of every type, two of
             pavement and grass), which the scripted human drives; it has a waypoint on gravel
             and on mud, so it is also the run that crosses the held-out terrain types.
Waypoints are given in the world's local ENU frame and as WGS-84 latitude/longitude through the
GPS origin of the base course (config/sim/course_loop.yaml), with the ECEF-based ENU frame the
daemon's GNSS code uses (firmware_bridge gps/local_frame.hpp).
"""
import math
import os
import subprocess

from . import lcmlog

ROOT = lcmlog.ROOT
FORBIDDEN_SETS = ("train", "val")   # training and model selection: never an experiment world
TUNING_SET = "val"   # the planner's own settings are tuned here (experiments run --tuning), never
                     # on the held-out worlds, and a tuning run never lands on the results page
TRAINING_TYPES = ("pavement", "grass", "rocks")
LEGEND = {"P": "pavement", "G": "grass", "R": "rocks", "X": "gravel", "M": "mud"}
WGS84_A = 6378137.0
WGS84_F = 1 / 298.257223563
WGS84_E2 = WGS84_F * (2 - WGS84_F)


def _origin():
    """origin_lat/lon/alt of config/sim/course_loop.yaml (the base course of every world)."""
    vals = {}
    with open(os.path.join(ROOT, "config", "sim", "course_loop.yaml")) as f:
        for line in f:
            s = line.split("#", 1)[0].strip()
            for k in ("origin_lat", "origin_lon", "origin_alt"):
                if s.startswith(k + ":"):
                    vals[k] = float(s.split(":", 1)[1])
    missing = [k for k in ("origin_lat", "origin_lon", "origin_alt") if k not in vals]
    if missing:
        raise ValueError("config/sim/course_loop.yaml: %s missing" % ", ".join(missing))
    return vals["origin_lat"], vals["origin_lon"], vals["origin_alt"]


def _ecef(lat, lon, h):
    la, lo = math.radians(lat), math.radians(lon)
    n = WGS84_A / math.sqrt(1 - WGS84_E2 * math.sin(la) ** 2)
    return ((n + h) * math.cos(la) * math.cos(lo), (n + h) * math.cos(la) * math.sin(lo),
            (n * (1 - WGS84_E2) + h) * math.sin(la))


def enu_to_geodetic(e, n, u=0.0, origin=None):
    """(lat, lon, h) of a point of the local ENU frame at `origin` (lat, lon, h)."""
    lat0, lon0, h0 = origin or _origin()
    la, lo = math.radians(lat0), math.radians(lon0)
    x0, y0, z0 = _ecef(lat0, lon0, h0)
    sl, cl, so, co = math.sin(la), math.cos(la), math.sin(lo), math.cos(lo)
    x = x0 - so * e - sl * co * n + cl * co * u
    y = y0 + co * e - sl * so * n + cl * so * u
    z = z0 + cl * n + sl * u
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1 - WGS84_E2))
    for _ in range(6):
        nn = WGS84_A / math.sqrt(1 - WGS84_E2 * math.sin(lat) ** 2)
        h = p / math.cos(lat) - nn
        lat = math.atan2(z, p * (1 - WGS84_E2 * nn / (nn + h)))
    nn = WGS84_A / math.sqrt(1 - WGS84_E2 * math.sin(lat) ** 2)
    return math.degrees(lat), math.degrees(lon), p / math.cos(lat) - nn


def geodetic_to_enu(lat, lon, h=0.0, origin=None):
    lat0, lon0, h0 = origin or _origin()
    la, lo = math.radians(lat0), math.radians(lon0)
    x0, y0, z0 = _ecef(lat0, lon0, h0)
    x, y, z = _ecef(lat, lon, h)
    dx, dy, dz = x - x0, y - y0, z - z0
    sl, cl, so, co = math.sin(la), math.cos(la), math.sin(lo), math.cos(lo)
    return (-so * dx + co * dy, -sl * co * dx - sl * so * dy + cl * dz,
            cl * co * dx + cl * so * dy + sl * dz)


def parse_world_txt(text):
    """world.txt of `hunter-sim world` -> dict (set, seed, cell_size, start, rows south first,
    waypoints)."""
    w = {"rows": {}, "waypoints": []}
    for line in text.splitlines():
        parts = line.split()
        if not parts:
            continue
        k = parts[0]
        if k == "set":
            w["set"] = parts[1]
        elif k == "seed":
            w["seed"] = int(parts[1])
        elif k == "cell_size":
            w["cell_size"] = float(parts[1])
        elif k == "start":
            w["start"] = [float(v) for v in parts[1:4]]
        elif k == "row":
            w["rows"][int(parts[1])] = parts[2]
        elif k == "waypoint":
            w["waypoints"].append([float(parts[1]), float(parts[2])])
    w["rows"] = [w["rows"][i] for i in sorted(w["rows"])]
    for k in ("set", "seed", "cell_size", "start"):
        if k not in w:
            raise ValueError("world.txt: no '%s' line" % k)
    return w


def load_world(sim, world_set, seed, cache_dir, tuning=False):
    """The world (set, seed) as hunter-sim generates it (cached in cache_dir); tuning: the
    validation set, and only it."""
    if tuning and world_set != TUNING_SET:
        raise ValueError("tuning runs on the '%s' worlds only, not '%s'" % (TUNING_SET, world_set))
    if world_set in FORBIDDEN_SETS and not tuning:
        raise ValueError("world set '%s' was used for training or model selection: experiments "
                         "run on held-out worlds only (heldout_location)" % world_set)
    d = os.path.join(cache_dir, "%s-%d" % (world_set, seed))
    path = os.path.join(d, "world.txt")
    if not os.path.isfile(path):
        os.makedirs(d, exist_ok=True)
        p = subprocess.run([sim, "world", "--world", world_set, "--seed", str(seed), "--out", d,
                            "--grid", "5", "--views", "0"], capture_output=True, text=True)
        if p.returncode != 0:
            raise ValueError("hunter-sim world --world %s --seed %d failed: %s"
                             % (world_set, seed, (p.stderr or p.stdout).strip()))
    with open(path) as f:
        return parse_world_txt(f.read())


def cell_type(world, x, y):
    c, r = int(x // world["cell_size"]), int(y // world["cell_size"])
    rows = world["rows"]
    if 0 <= r < len(rows) and 0 <= c < len(rows[r]):
        return LEGEND[rows[r][c]]
    return None


def loop6(world, ring=0.7):
    """The six-waypoint autonomous course of a world (see the module's doc)."""
    size, rows = world["cell_size"], world["rows"]
    width, depth = len(rows[0]) * size, len(rows) * size
    cx, cy = width / 2, depth / 2
    cells = [((c + 0.5) * size, (r + 0.5) * size) for r in range(len(rows))
             for c in range(len(rows[r])) if LEGEND[rows[r][c]] in TRAINING_TYPES]
    wps = []
    for k in range(6):
        a = math.radians(-90 + 60 * k)  # the first at the south, counter-clockwise
        px, py = cx + ring * cx * math.cos(a), cy + ring * cy * math.sin(a)
        free = [p for p in cells if list(p) not in wps]
        best = min(free, key=lambda p: math.hypot(p[0] - px, p[1] - py))
        wps.append([best[0], best[1]])
    return wps


def course(world, name):
    """{'name', 'waypoints' (ENU), 'waypoints_lla', 'start' [x, y, yaw], 'terrains'}."""
    if name == "loop6":
        wps = loop6(world)
    elif name == "world":
        wps = [list(p) for p in world["waypoints"]]
    else:
        raise ValueError("no course '%s' (loop6, world)" % name)
    if len(wps) < 2:
        raise ValueError("course %s: fewer than two waypoints" % name)
    yaw = math.atan2(wps[1][1] - wps[0][1], wps[1][0] - wps[0][0])
    length = sum(math.hypot(wps[(i + 1) % len(wps)][0] - wps[i][0],
                            wps[(i + 1) % len(wps)][1] - wps[i][1]) for i in range(len(wps)))
    return {"name": name, "waypoints": wps,
            "waypoints_lla": [list(enu_to_geodetic(x, y)[:2]) for x, y in wps],
            "start": [wps[0][0], wps[0][1], yaw], "length_m": length,
            "terrains": [cell_type(world, x, y) for x, y in wps]}
