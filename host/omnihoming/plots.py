"""The demo's pictures (PNG, matplotlib): what the paper's Figs. 3, 4, 6 and 7 show, and the path.

Each function draws one figure from data it is given and writes it to ``path``; none computes any
part of the method (that is the homing core's).
"""

import math

import matplotlib

matplotlib.use("Agg")  # files only: no display needed, none used

import matplotlib.pyplot as plt  # noqa: E402  (after the backend is chosen)
import numpy as np  # noqa: E402

from omnihoming.method.geometry import polar_to_xy, wrap180  # noqa: E402


def _angles(n, step_deg):
    return np.arange(n) * step_deg


def _feature_marks(ax, scan, values_at):
    thetas = [f.theta_deg for f in scan.features]
    ys = [values_at(t) for t in thetas]
    ax.plot(thetas, ys, "r+", markersize=9, markeredgewidth=1.5, label="features")
    for i, (t, y) in enumerate(zip(thetas, ys)):
        ax.annotate(str(i), (t, y), textcoords="offset points", xytext=(0, 6), fontsize=6,
                    ha="center", color="darkred")


def _sample_at(samples, step_deg):
    samples = np.asarray(samples, dtype=float)

    def at(theta_deg):
        return samples[int(round(theta_deg / step_deg)) % len(samples)]

    return at


def plot_profiles(target, current, path):
    """I(θ) and R(θ) at both places with their features marked (paper Figs. 3 and 4)."""
    fig, axes = plt.subplots(4, 1, figsize=(11, 10), sharex=True)
    rows = [("I_c(θ), current place", current, "intensity"), ("I_t(θ), target place", target, "intensity"),
            ("R_c(θ), current place", current, "range"), ("R_t(θ), target place", target, "range")]
    for ax, (title, scan, kind) in zip(axes, rows):
        if kind == "intensity":
            samples, step, unit = scan.intensity, scan.intensity_step_deg, "counts"
        else:
            samples, step, unit = scan.ranges_mm, scan.range_step_deg, "mm"
        if samples is None:
            ax.text(0.5, 0.5, "no raw profile in this scan", transform=ax.transAxes, ha="center")
        else:
            ax.plot(_angles(len(samples), step), samples, lw=0.7,
                    color="tab:blue" if kind == "intensity" else "tab:green")
            _feature_marks(ax, scan, _sample_at(samples, step))
        ax.set_title(title, fontsize=9, loc="left")
        ax.set_ylabel(unit)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("θ (degrees, counter-clockwise from the index mark)")
    axes[-1].set_xlim(0, 360)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_matches(target, current, pairs, path):
    """The matched feature pairs: current features (top) joined to their target features (bottom)."""
    fig, ax = plt.subplots(figsize=(11, 3.6))
    for f in current.features:
        ax.plot([f.theta_deg], [1.0], "b|", markersize=12)
    for f in target.features:
        ax.plot([f.theta_deg], [0.0], "g|", markersize=12)
    for i, j in zip(*pairs):
        tc, tt = current.features[i].theta_deg, target.features[j].theta_deg
        ax.plot([tc, tt], [1.0, 0.0], "-", color="tab:red", lw=0.8, alpha=0.8)
        ax.annotate("(%d,%d)" % (i, j), (tc, 1.0), textcoords="offset points", xytext=(0, 8),
                    fontsize=6, ha="center")
    ax.set_yticks([0, 1], ["target F_tj", "current F_ci"])
    ax.set_xlim(0, 360)
    ax.set_ylim(-0.4, 1.5)
    ax.set_xlabel("θ (degrees)")
    ax.set_title("%d matched pairs (paper §2.4)" % len(pairs[0]), fontsize=9, loc="left")
    ax.grid(alpha=0.3, axis="x")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _triangle(ax, mab, color, label):
    m, a, b = mab
    if a == 0 and b == 0:
        ax.plot([m, m], [0, 1], color=color, label=label)
    else:
        ax.plot([m - a, m, m + b], [0, 1, 0], color=color, label=label)


def _from_cuts(ax, cuts, color, label):
    """A membership function drawn from its α-cuts [[level, lo, hi], ...] (outline of the cuts)."""
    if not cuts:
        ax.text(0.5, 0.5, "undefined at every level", transform=ax.transAxes, ha="center")
        return
    cuts = sorted(cuts)
    levels = [c[0] for c in cuts]
    lo = [c[1] for c in cuts]
    hi = [c[2] for c in cuts]
    ax.plot(lo + hi[::-1], levels + levels[::-1], color=color, label=label)
    ax.fill_betweenx(levels, lo, hi, color=color, alpha=0.15)


def plot_pair_fuzzy(pair, path, title=""):
    """One pair's fuzzy inputs r̃_t, r̃_c, θ̃_t, θ̃_c and outputs l̃, α̃ (paper Figs. 6 and 7).

    ``pair`` is one entry of ``solve --json``'s ``pairs`` (inputs as [m, a, b]; cuts as
    [[level, lo, hi], ...]).
    """
    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5))
    inputs = pair["inputs"]
    _triangle(axes[0, 0], inputs["r_t"], "tab:green", "r̃_t (target)")
    _triangle(axes[0, 0], inputs["r_c"], "tab:blue", "r̃_c (current)")
    axes[0, 0].set_xlabel("range (mm)")
    # Bearings: each triangle about its own centre, as the two centres may be far apart.
    tt, tc = inputs["theta_t"], inputs["theta_c"]
    _triangle(axes[0, 1], [0.0, tt[1], tt[2]], "tab:green", "θ̃_t − %.2f° (target)" % tt[0])
    _triangle(axes[0, 1], [0.0, tc[1], tc[2]], "tab:blue", "θ̃_c − %.2f° (current)" % tc[0])
    axes[0, 1].set_xlabel("bearing about its centre (degrees)")
    _from_cuts(axes[1, 0], pair["l_cuts"], "tab:red", "l̃ (exact α-cuts)")
    axes[1, 0].axvline(pair["l_mm"], color="k", ls="--", lw=0.8, label="COA %.0f mm" % pair["l_mm"])
    axes[1, 0].set_xlabel("l (mm)")
    cuts = pair["alpha_cuts"]
    if cuts:
        # The cuts are unwrapped around the core value; shift the branch so the core is in [0, 360).
        core = (max(cuts)[1] + max(cuts)[2]) / 2.0
        shift = 360.0 * math.floor(core / 360.0)
        cuts = [[h, lo - shift, hi - shift] for h, lo, hi in cuts]
    _from_cuts(axes[1, 1], cuts, "tab:purple", "α̃ (exact α-cuts)")
    if pair.get("alpha_deg") is not None and cuts:
        core = (max(cuts)[1] + max(cuts)[2]) / 2.0
        a = core + wrap180(pair["alpha_deg"] - core)
        axes[1, 1].axvline(a, color="k", ls="--", lw=0.8, label="COA %.1f°" % pair["alpha_deg"])
    axes[1, 1].set_xlabel("α (degrees)")
    for ax in axes.flat:
        ax.set_ylabel("membership")
        ax.set_ylim(0, 1.05)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title or "pair (%d, %d)" % (pair["current"], pair["target"]), fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_path(world, target_xy, start_xy, poses, path, estimates=(), zoom_mm=150.0,
              title="homing on the virtual board's world"):
    """The world map with the target, the start and the robot's homing path; beside it a zoom of
    the last ``zoom_mm`` around the target, where the final steps are. Poses are (x, y) or
    (x, y, heading_deg); a heading is drawn as a short arrow (the scanner's index mark)."""
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.2), gridspec_kw={"width_ratios": [1.15, 1]})
    xs = [p[0] for p in poses]
    ys = [p[1] for p in poses]
    for ax in axes:
        for i in range(len(world.ax)):
            ax.plot([world.ax[i], world.bx[i]], [world.ay[i], world.by[i]], "-", color="0.25", lw=1.4)
        ax.plot(xs, ys, "o-", color="tab:blue", ms=4, lw=1.2, label="robot path (true poses)")
        ax.plot([start_xy[0]], [start_xy[1]], "s", color="tab:orange", ms=8, label="start (current place)")
        ax.plot([target_xy[0]], [target_xy[1]], "*", color="tab:red", ms=14, label="target place")
        turned = [p for p in poses if len(p) > 2]
        if turned:
            ax.quiver([p[0] for p in turned], [p[1] for p in turned],
                      [math.cos(math.radians(p[2])) for p in turned],
                      [math.sin(math.radians(p[2])) for p in turned], color="tab:green",
                      width=0.004, scale=30, label="heading (index mark)")
        for (x, y), (l_mm, a_deg) in zip((p[:2] for p in poses), estimates):
            if l_mm is None:
                continue
            # where this step's estimate puts the target: here − l·u(α)
            vx, vy = polar_to_xy(l_mm, a_deg)
            ex, ey = x - vx, y - vy
            ax.plot([x, ex], [y, ey], ":", color="tab:red", lw=0.8)
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.grid(alpha=0.3)
    axes[0].set_title(title, fontsize=10)
    axes[0].legend(fontsize=7, loc="best")
    axes[1].set_xlim(target_xy[0] - zoom_mm, target_xy[0] + zoom_mm)
    axes[1].set_ylim(target_xy[1] - zoom_mm, target_xy[1] + zoom_mm)
    for i, p in enumerate(poses):
        axes[1].annotate(str(i), (p[0], p[1]), textcoords="offset points", xytext=(4, 4), fontsize=7)
    axes[1].set_title("within %.0f mm of the target (dotted: each step's estimate)" % zoom_mm, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
