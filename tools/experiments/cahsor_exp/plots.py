"""The plots of the experiments and of the demo's side by side (matplotlib, Agg)."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import metrics, recording  # noqa: E402

TERRAIN_COLORS = {"pavement": "#8a8a8f", "grass": "#4c9a3a", "rocks": "#8b6b4a",
                  "gravel": "#c9bca8", "mud": "#5a4030"}
LABELS = {"sliding": "sliding [m/s]", "roll": "roll [rad/s²]", "bumpiness": "bumpiness [m/s³]",
          "speed": "speed [m/s]"}


def terrain_map(ax, world):
    size, rows = world["cell_size"], world["rows"]
    from .worlds import LEGEND
    for r, row in enumerate(rows):
        for c, ch in enumerate(row):
            typ = LEGEND[ch]
            ax.add_patch(plt.Rectangle((c * size, r * size), size, size,
                                       color=TERRAIN_COLORS[typ], alpha=0.5, lw=0))
            ax.text(c * size + size / 2, r * size + size / 2, typ[:4], ha="center", va="center",
                    fontsize=5, alpha=0.6)
    ax.set_xlim(0, len(rows[0]) * size)
    ax.set_ylim(0, len(rows) * size)
    ax.set_aspect("equal")


def path(ax, world, series, waypoints, title, vmax=4.8):
    if world is not None:
        terrain_map(ax, world)
    m = series["window"]
    sc = ax.scatter(series["x"][m][::4], series["y"][m][::4], c=series["speed"][m][::4], s=1.5,
                    cmap="viridis", vmin=0, vmax=vmax)
    w = np.array(list(waypoints) + [waypoints[0]])
    ax.plot(w[:, 0], w[:, 1], "w--", lw=0.6)
    ax.plot(w[:, 0], w[:, 1], "r*", ms=7)
    ax.set_title(title, fontsize=8)
    ax.tick_params(labelsize=6)
    return sc


def paths_figure(out, panels, world_of, vmax=4.8):
    """One panel per (title, series, waypoints, world) with the path coloured by speed."""
    n = len(panels)
    cols = min(3, n)
    rows = (n + cols - 1) // cols
    fig, axs = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.6 * rows), squeeze=False)
    sc = None
    for ax, (title, series, wps, world) in zip(axs.flat, panels):
        sc = path(ax, world, series, wps, title, vmax)
    for ax in list(axs.flat)[n:]:
        ax.axis("off")
    if sc is not None:
        fig.colorbar(sc, ax=axs.ravel().tolist(), label="speed [m/s]", shrink=0.8)
    fig.savefig(out, dpi=110)
    plt.close(fig)


def bars(out, names, rows, title):
    """rows: {label: [(value, err or None) per name]} -> one bar group per metric label."""
    labels = list(rows)
    fig, axs = plt.subplots(1, len(labels), figsize=(3.2 * len(labels), 3.4))
    axs = np.atleast_1d(axs)
    for ax, lab in zip(axs, labels):
        vals = [v if v is not None else np.nan for v, _ in rows[lab]]
        errs = [e if e is not None else 0 for _, e in rows[lab]]
        ax.bar(range(len(names)), vals, yerr=errs, capsize=3, color="C0")
        ax.set_xticks(range(len(names)))
        ax.set_xticklabels(names, rotation=60, ha="right", fontsize=6)
        ax.set_title(lab, fontsize=8)
        ax.tick_params(labelsize=6)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def shade(ax, series):
    t, ter = series["t"], series["terrain"]
    if len(t) == 0:
        return
    start = 0
    for i in range(1, len(t) + 1):
        if i == len(t) or ter[i] != ter[start]:
            ax.axvspan(t[start], t[i - 1], color=TERRAIN_COLORS.get(ter[start], "w"), alpha=0.25,
                       lw=0)
            start = i


def speed_profiles(out, runs, title):
    """runs: [(label, series)] -> speed over time, terrain shaded (of the first)."""
    fig, axs = plt.subplots(len(runs), 1, figsize=(10, 1.9 * len(runs) + 0.6), sharex=True,
                            squeeze=False)
    for ax, (lab, s) in zip(axs[:, 0], runs):
        shade(ax, s)
        ax.plot(s["t"][::4], s["speed"][::4], "k", lw=0.6, label="vehicle")
        if "cmd_t" in s:
            ax.plot(s["cmd_t"], s["hv"], lw=0.5, alpha=0.7, label="human")
            ax.plot(s["cmd_t"], s["ov"], lw=0.6, alpha=0.8, label="sent (0x111)")
        ax.set_ylabel("m/s", fontsize=7)
        ax.set_title(lab, fontsize=8)
        ax.tick_params(labelsize=6)
    axs[0, 0].legend(fontsize=6, loc="upper right")
    axs[-1, 0].set_xlabel("simulated time [s] (background: terrain under the vehicle)")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def binding_over_time(out, runs, title):
    """What bound the command at every tick: the learned filter's binding constraint
    (CAHSOR_FILTER) where the run has it, and the envelope's active clamps."""
    names = list(recording.CLAMP_NAMES.items())
    fig, axs = plt.subplots(len(runs), 1, figsize=(10, 1.9 * len(runs) + 0.6), sharex=True,
                            squeeze=False)
    for ax, (lab, s) in zip(axs[:, 0], runs):
        if "cmd_t" not in s:
            ax.set_title(lab + ": no daemon recording", fontsize=8)
            continue
        shade(ax, s)
        yl = []
        for j, (code, name) in enumerate(names[:6]):
            on = ((s["clamp_mask"] >> code) & 1).astype(bool)
            ax.plot(s["cmd_t"][on], np.full(on.sum(), j), "|", ms=4, color="C%d" % j)
            yl.append("envelope: " + name)
        filt = list(s.get("filter", []))
        if filt:
            labs = sorted({b for _, b in filt})
            for k, b in enumerate(labs):
                ts = [t for t, x in filt if x == b]
                ax.plot(ts, np.full(len(ts), len(yl) + k), "|", ms=4, color="k")
            yl += ["filter: " + b for b in labs]
        else:
            ax.text(0.01, 0.9, "filter binding constraint: n/a (no CAHSOR_FILTER)",
                    transform=ax.transAxes, fontsize=6)
        ax.set_yticks(range(len(yl)))
        ax.set_yticklabels(yl, fontsize=5)
        ax.set_title(lab, fontsize=8)
    axs[-1, 0].set_xlabel("simulated time [s]")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def per_terrain_bars(out, arms, title):
    """arms: [(label, result)] -> per terrain, the max sliding, max roll, mean bumpiness and
    mean speed of each arm."""
    terr = [t for t in metrics.TERRAINS if any(t in r["per_terrain"] for _, r in arms)]
    keys = [("sliding", "max", "max sliding [m/s]"), ("roll", "max", "max roll [rad/s²]"),
            ("roll", "p95", "p95 roll [rad/s²]"), ("bumpiness", "mean", "mean bumpiness [m/s³]"),
            (None, "mean_speed_mps", "mean speed [m/s]")]
    fig, axs = plt.subplots(1, len(keys), figsize=(3.0 * len(keys), 3.2))
    w = 0.8 / max(1, len(arms))
    for ax, (k, stat, lab) in zip(axs, keys):
        for j, (name, r) in enumerate(arms):
            vals = []
            for t in terr:
                e = r["per_terrain"].get(t)
                vals.append(np.nan if e is None else (e[stat] if k is None else e[k][stat]))
            ax.bar(np.arange(len(terr)) + j * w, vals, w, label=name)
        ax.set_xticks(np.arange(len(terr)) + w * (len(arms) - 1) / 2)
        ax.set_xticklabels(terr, fontsize=6, rotation=30)
        ax.set_title(lab, fontsize=8)
        ax.tick_params(labelsize=6)
    axs[0].legend(fontsize=6)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def load_series(path):
    z = np.load(path, allow_pickle=True)
    s = {k: z[k] for k in z.files}
    if "filter" in s:
        s["filter"] = [tuple(x) for x in s["filter"]]
    return s
