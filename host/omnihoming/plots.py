"""The pictures: what ``homing scan``, ``solve``, ``where``, ``go``, ``route`` and ``locate`` did
(their ``--plot FILE``) and the demo's figures (the paper's Figs. 3, 4, 6 and 7, and the path).

Each function draws one figure from data it is given and writes it to ``path`` (PNG, or SVG when the
name ends in ``.svg``); none computes any part of the method (that is the homing core's). matplotlib
is imported when the first picture is drawn, not with this module, so a command that draws nothing
does not pay for it (and runs where matplotlib is missing: ``check_plot_path`` says so, exit 2,
before any scan is spent).
"""

import math
import os

import numpy as np

from omnihoming.errors import BadInput, error_for_os_error
from omnihoming.fw import World
from omnihoming.method.geometry import polar_to_xy, wrap180
from omnihoming.report import scan_truth, world_bearing
from omnihoming.scanfile import check_output

#: The file types ``--plot`` writes, by the name's ending.
FORMATS = {".png": "png", ".svg": "svg"}
#: Resolution of a PNG (dots per inch): a figure of W × H inches is W·DPI × H·DPI pixels.
DPI = 110
#: Figure sizes (inches) of the commands' pictures.
SCAN_SIZE = (11.0, 5.2)
SOLUTION_SIZE = (15.0, 5.4)
PATH_SIZE = (13.0, 6.2)
LOCATE_SIZE = (12.0, 5.0)

#: The demo's colours, one meaning each: target green, current blue, matched red, set aside grey.
TARGET_C, CURRENT_C, PAIR_C, ASIDE_C, TRUTH_C = "tab:green", "tab:blue", "tab:red", "0.6", "k"


def _pyplot():
    """matplotlib's pyplot on the file-only backend (imported on first use)."""
    try:
        import matplotlib
    except ImportError:
        raise BadInput("--plot needs matplotlib, which is not installed (pip install matplotlib)") \
            from None
    matplotlib.use("Agg")  # files only: no display needed, none used
    import matplotlib.pyplot as plt

    return plt


def check_plot_path(path, option="--plot"):
    """Refuse (BadInput, exit 2) a ``--plot`` file that could not be written, before any work:
    an ending other than .png or .svg, a path ``check_output`` refuses, matplotlib missing."""
    ext = os.path.splitext(str(path))[1].lower()
    if ext not in FORMATS:
        raise BadInput("%s %s: give a file ending in %s" % (option, path, " or ".join(FORMATS)))
    check_output(str(path), option)
    _pyplot()
    return path


def _save(fig, path):
    """Write ``fig`` to ``path`` (whole or not at all: a temporary file beside it, then a rename)
    and close it; a medium that refuses the bytes is OutputError (exit 4)."""
    plt = _pyplot()
    real = os.path.realpath(str(path))
    ext = os.path.splitext(real)[1].lower()
    tmp = "%s.tmp%d%s" % (real, os.getpid(), ext)
    try:
        fig.savefig(tmp, dpi=DPI, format=FORMATS.get(ext, "png"))
        os.replace(tmp, real)
    except OSError as exc:
        raise error_for_os_error(exc, "cannot write the picture %s" % path) from None
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.unlink(tmp)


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


def _quiet_rlabels(ax, bearings_deg, bins=4):
    """A polar axes' radius labels: about ``bins`` of them, small, along the ray in the middle of
    the widest gap between ``bearings_deg`` (where the data is: the features, the candidates), so
    that no label sits on a mark."""
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(nbins=bins))
    ax.tick_params(axis="y", labelsize=7, labelcolor="0.35")
    b = sorted(float(t) % 360.0 for t in bearings_deg)
    if not b:
        ax.set_rlabel_position(22.5)
        return
    gaps = [((b[(k + 1) % len(b)] - b[k]) % 360.0 or 360.0, b[k]) for k in range(len(b))]
    width, start = max(gaps)
    ax.set_rlabel_position((start + width / 2.0) % 360.0)


def plot_profiles(target, current, path):
    """I(θ) and R(θ) at both places with their features marked (paper Figs. 3 and 4)."""
    fig, axes = _pyplot().subplots(4, 1, figsize=(11, 10), sharex=True)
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
    _save(fig, path)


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
    fig, axes = _pyplot().subplots(2, 2, figsize=(10, 6.5))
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
    _save(fig, path)


def _legend(ax, **kw):
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize=7, **kw)


# --- homing scan --plot ---------------------------------------------------------------------------


def plot_scan(scan, path, title="scan"):
    """One scan in polar form, θ counter-clockwise from the index mark (0° to the right): the range
    profile R(θ) with each feature at (θ̂, r̂), and the intensity profile I(θ) with each feature at
    its edge. A scan without its raw profiles (``scan`` without ``--raw``) shows the features."""
    plt = _pyplot()
    fig = plt.figure(figsize=SCAN_SIZE)
    feats = scan.features or []
    th = np.radians([f.theta_deg for f in feats])
    ax = fig.add_subplot(1, 2, 1, projection="polar")
    if scan.ranges_mm is not None:
        n = len(scan.ranges_mm)
        ang = np.radians(np.arange(n + 1) * scan.range_step_deg)
        r = np.asarray(list(scan.ranges_mm) + [scan.ranges_mm[0]], float) / 1000.0
        ax.plot(ang, r, lw=0.8, color="tab:green", label="R(θ), sonar")
    rr = np.asarray([f.r_mm for f in feats], float) / 1000.0
    ax.plot(th, rr, "r+", ms=8, mew=1.4, label="features (θ̂, r̂)")
    for i, (t, r) in enumerate(zip(th, rr)):
        ax.annotate(str(i), (t, r), textcoords="offset points", xytext=(3, 3), fontsize=6,
                    color="darkred")
    _quiet_rlabels(ax, [f.theta_deg for f in feats])
    ax.set_title("range (m)", fontsize=9)
    _legend(ax, loc="lower left", bbox_to_anchor=(-0.12, -0.12))
    ax = fig.add_subplot(1, 2, 2, projection="polar")
    if scan.intensity is not None:
        n = len(scan.intensity)
        ang = np.radians(np.arange(n + 1) * scan.intensity_step_deg)
        inten = np.asarray(list(scan.intensity) + [scan.intensity[0]], float)
        ax.plot(ang, inten, lw=0.6, color="tab:blue", label="I(θ), line sensor")
        at = _sample_at(scan.intensity, scan.intensity_step_deg)
        ys = [at(f.theta_deg) for f in feats]
        ax.plot(th, ys, "r+", ms=8, mew=1.4, label="features (edges)")
        _quiet_rlabels(ax, [f.theta_deg for f in feats])
        ax.set_title("intensity (counts)", fontsize=9)
        _legend(ax, loc="lower left", bbox_to_anchor=(-0.12, -0.12))
    else:
        ax.set_axis_off()
        ax.text(0.5, 0.5, "no raw profiles in this scan\n(take it with 'homing scan --raw')",
                transform=ax.transAxes, ha="center", va="center", fontsize=9)
    fig.suptitle("%s: %d features, θ counter-clockwise from the index mark (0°)"
                 % (title, len(feats)), fontsize=10)
    fig.tight_layout()
    _save(fig, path)


# --- homing solve / where --plot ------------------------------------------------------------------


def set_aside(solution):
    """The indices into ``solution.pairs`` of the matched pairs the answer set aside: those the
    fusion gave no weight (a robust fit's outliers)."""
    return [k for k, p in enumerate(solution.pairs) if not p.weight > 0.0]


def _uncertainty_outline(l_mm, alpha_deg, l_sigma, alpha_sigma, k=2.0):
    """The outline (xs, ys) of the region l ± kσ_l, α ± kσ_α around the answer (an annular
    sector, or a circle of radius kσ_l when there is no bearing)."""
    if alpha_deg is None or alpha_sigma is None:
        t = np.linspace(0, 2 * math.pi, 60)
        return (k * (l_sigma or 0.0)) * np.cos(t), (k * (l_sigma or 0.0)) * np.sin(t)
    lo, hi = max(0.0, l_mm - k * (l_sigma or 0.0)), l_mm + k * (l_sigma or 0.0)
    a = np.radians(alpha_deg + np.linspace(-k * alpha_sigma, k * alpha_sigma, 30))
    xs = np.concatenate([lo * np.cos(a), hi * np.cos(a[::-1]), [lo * math.cos(a[0])]])
    ys = np.concatenate([lo * np.sin(a), hi * np.sin(a[::-1]), [lo * math.sin(a[0])]])
    return xs, ys


#: The panel's corners (axes fractions of an inset's lower left) and their legend locations.
_CORNERS = (((0.60, 0.56), "upper right"), ((0.04, 0.56), "upper left"),
            ((0.04, 0.04), "lower left"), ((0.60, 0.04), "lower right"))


def _close_up(zx, xs, ys, answer, truth, span, points_frac):
    """An inset of ``zx`` close about the answer, when its 2σ region (``xs``, ``ys``) is too small
    to be seen at the panel's scale (under 8 % of its ``span``): the region, the answer and the
    truth (if it is near), in the corner farthest from the panel's points (``points_frac``, in axes
    fractions). → where the panel's legend goes: the next farthest corner ("best" when no inset)."""
    extent = max(float(np.ptp(xs)), float(np.ptp(ys))) if len(xs) else 0.0
    if extent >= 0.08 * span:
        return "best"

    def room(corner):  # distance from the corner's inset box to the nearest point
        (x0, y0), _ = corner
        return min(math.hypot(max(x0 - px, 0.0, px - x0 - 0.36), max(y0 - py, 0.0, py - y0 - 0.36))
                   for px, py in points_frac)

    ranked = sorted(_CORNERS, key=room, reverse=True)
    ix = zx.inset_axes([ranked[0][0][0], ranked[0][0][1], 0.36, 0.36])
    ix.fill(xs, ys, color=CURRENT_C, alpha=0.25)
    ix.plot(xs, ys, "-", color=CURRENT_C, lw=0.8)
    ix.plot([answer[0]], [answer[1]], "s", color=CURRENT_C, ms=5, zorder=5)
    half = max(0.75 * extent, 5.0)
    if truth is not None and math.hypot(truth[0] - answer[0], truth[1] - answer[1]) < 3.0 * half:
        half = max(half, 1.25 * math.hypot(truth[0] - answer[0], truth[1] - answer[1]))
        ix.plot([truth[0]], [truth[1]], "o", mfc="none", mec=TRUTH_C, ms=9, mew=1.2, zorder=6)
    ix.set_xlim(answer[0] - half, answer[0] + half)
    ix.set_ylim(answer[1] - half, answer[1] + half)
    ix.set_aspect("equal", adjustable="box")
    ix.tick_params(labelsize=6)
    ix.grid(alpha=0.3)
    ix.set_title("close up: 2σ region", fontsize=7)
    zx.indicate_inset_zoom(ix, edgecolor="0.5")
    return ranked[1][1]


def plot_solution(target, current, solution, path, title="solve"):
    """What a solve did, in the target scan's frame (x along its index mark): the target place T at
    the origin, the answer C = l·u(α), the landmark each matched pair puts in the room seen from
    both places (used: red; set aside: grey) and the truth when both scans carry a pose (left); the
    answer close up with its 2σ region and the way home (middle); both scans' features by bearing,
    the current's turned by the estimated rotation φ, joined pair by pair (right)."""
    plt = _pyplot()
    fig, (ax, zx, bx) = plt.subplots(1, 3, figsize=SOLUTION_SIZE,
                                     gridspec_kw={"width_ratios": [1, 0.8, 1.2]})
    aside = set(set_aside(solution))
    truth = scan_truth(target, current)
    tx, ty = (None, None) if truth is None else polar_to_xy(truth[0], truth[1] or 0.0)
    answered = solution.answerable and solution.l_mm is not None
    cx, cy = (0.0, 0.0)
    if answered and solution.alpha_deg is not None:
        cx, cy = polar_to_xy(solution.l_mm, solution.alpha_deg)
    u = solution.uncertainty or {}
    for a in (ax, zx):
        a.plot([0], [0], "*", color=TARGET_C, ms=15, label="target place T", zorder=5)
        if answered:
            a.plot([cx], [cy], "s", color=CURRENT_C, ms=8, label="current place C (answer)",
                   zorder=5)
        if truth is not None:
            a.plot([tx], [ty], "o", mfc="none", mec=TRUTH_C, ms=12, mew=1.4,
                   label="truth (virtual board)", zorder=6)
        a.set_aspect("equal", adjustable="datalim")
        a.grid(alpha=0.3)
        a.set_xlabel("x (mm, along the target's index mark)")
    ax.set_ylabel("y (mm)")
    words, legend_at = [], "best"
    if answered:
        for k, p in enumerate(solution.pairs):
            rt, tt, rc, tc = (p.inputs[n][0] for n in ("r_t", "theta_t", "r_c", "theta_c"))
            lt = polar_to_xy(rt, tt)
            lc = polar_to_xy(rc, tc)  # θ_c already turned into the target's frame
            lc = (cx + lc[0], cy + lc[1])
            c = ASIDE_C if k in aside else PAIR_C
            ax.plot([0, lt[0]], [0, lt[1]], "-", color=TARGET_C, lw=0.4, alpha=0.5)
            ax.plot([cx, lc[0]], [cy, lc[1]], "-", color=CURRENT_C, lw=0.4, alpha=0.5)
            ax.plot([lt[0], lc[0]], [lt[1], lc[1]], "-", color=c, lw=1.4)
            ax.plot([lt[0]], [lt[1]], "o", color=c, ms=3)
        ax.plot([], [], "-o", color=PAIR_C, ms=3, label="a pair's landmark (from T, from C)")
        if aside:
            ax.plot([], [], "-o", color=ASIDE_C, ms=3, label="set aside (%d)" % len(aside))
        xs, ys = _uncertainty_outline(solution.l_mm, solution.alpha_deg, u.get("l_sigma_mm"),
                                      u.get("alpha_sigma_deg"))
        if solution.alpha_deg is None:  # no bearing: a circle about C (at T)
            xs, ys = xs + cx, ys + cy
        zx.fill(xs, ys, color=CURRENT_C, alpha=0.25, label="2σ of the answer")
        if solution.alpha_deg is not None:
            zx.annotate("", xy=(0, 0), xytext=(cx, cy),
                        arrowprops=dict(arrowstyle="->", color=CURRENT_C, lw=1.6))
            zx.plot([], [], "-", color=CURRENT_C, label="the way home")
        words.append("l = %.0f mm ± %s" % (solution.l_mm, "-" if u.get("l_sigma_mm") is None
                                          else "%.0f" % u["l_sigma_mm"]))
        if solution.alpha_deg is not None:
            words.append("α = %.1f° ± %s" % (solution.alpha_deg % 360.0,
                                             "-" if u.get("alpha_sigma_deg") is None
                                             else "%.1f°" % u["alpha_sigma_deg"]))
        elif solution.here:
            words.append("here: no bearing")
        span = max(abs(cx), abs(cy), 1.0)
        pad = max(0.3 * span, 4.0 * (u.get("l_sigma_mm") or 0.0), 40.0)
        pts_x = [0.0, cx] + ([tx] if tx is not None else [])
        pts_y = [0.0, cy] + ([ty] if ty is not None else [])
        mx, my = (min(pts_x) + max(pts_x)) / 2.0, (min(pts_y) + max(pts_y)) / 2.0
        half = max(max(pts_x) - min(pts_x), max(pts_y) - min(pts_y)) / 2.0 + pad
        zx.set_aspect("equal", adjustable="box")
        zx.set_xlim(mx - half, mx + half)
        zx.set_ylim(my - half, my + half)
        frac = [((x - mx + half) / (2 * half), (y - my + half) / (2 * half))
                for x, y in zip(pts_x, pts_y)]
        legend_at = _close_up(zx, xs, ys, (cx, cy), None if tx is None else (tx, ty), 2 * half,
                              frac)
    else:
        for a in (ax, zx):
            a.text(0.5, 0.6, "no answer:\n%s" % (solution.reason or "?"), transform=a.transAxes,
                   ha="center", fontsize=8, wrap=True)
    ax.set_title("%s: the room in the target scan's frame" % title, fontsize=9, loc="left")
    zx.set_title(", ".join(words) or "no answer", fontsize=9, loc="left")
    _legend(ax, loc="lower left")
    _legend(zx, loc=legend_at)
    phi = solution.rotation_deg or 0.0
    for f in current.features or []:
        bx.plot([(f.theta_deg + phi) % 360.0], [1.0], "|", color=CURRENT_C, ms=12)
    for f in target.features or []:
        bx.plot([f.theta_deg], [0.0], "|", color=TARGET_C, ms=12)
    for k, p in enumerate(solution.pairs):
        tc = (current.features[p.current].theta_deg + phi) % 360.0
        tt = target.features[p.target].theta_deg
        if abs(tc - tt) > 180.0:  # a pair across 0°: draw it to the nearer copy
            tc += 360.0 if tc < tt else -360.0
        bx.plot([tc, tt], [1.0, 0.0], "--" if k in aside else "-",
                color=ASIDE_C if k in aside else PAIR_C, lw=0.9)
    bx.set_yticks([0, 1], ["target θ", "current\nθ + φ"])
    bx.set_xlim(0, 360)
    bx.set_ylim(-0.3, 1.3)
    bx.set_xlabel("bearing (degrees, the target scan's frame)")
    bx.grid(alpha=0.3, axis="x")
    rot = "φ = %.2f°" % (phi % 360.0) if solution.rotation_deg is not None else "φ not fixed"
    bx.set_title("%d current + %d target features, %d pairs (%d set aside), %s"
                 % (solution.n_current, solution.n_target, len(solution.pairs), len(aside), rot),
                 fontsize=9, loc="left")
    fig.tight_layout()
    _save(fig, path)


# --- homing go / route --plot, the demo's path -----------------------------------------------------


def _walls(ax, world):
    for i in range(len(world.ax)):
        ax.plot([world.ax[i], world.bx[i]], [world.ay[i], world.by[i]], "-", color="0.25", lw=1.4)


def board_world(opened):
    """The world of the virtual board a command started (``rig.connect.Board.virtual``), for
    ``plot_homing``'s walls; None for a board the command was given (its world is not known here)."""
    virtual = getattr(opened, "virtual", None)
    return None if virtual is None else World.load(str(virtual.world))


def plot_homing(legs, path, world=None, zoom_mm=150.0, title="homing"):
    """A ``go`` (one leg) or a ``route`` (several): each leg a ``(target_scan, HomingRun)``.

    With the true poses (a virtual board) the picture is the world (its walls when ``world`` is
    given): the robot's true path with its heading, each target place, and where each step's
    estimate put the target (dotted, from the pose it was taken at); beside it a zoom of the last
    ``zoom_mm`` around the last target. Without them (a real robot) each step's estimated position
    in its target scan's frame, the target at the origin."""
    plt = _pyplot()
    posed = all(s.pose is not None for _t, run in legs for s in run.steps)
    fig, axes = plt.subplots(1, 2 if posed else 1, figsize=PATH_SIZE if posed else (7.5, 6.2),
                             gridspec_kw={"width_ratios": [1.15, 1]} if posed else None,
                             squeeze=False)
    axes = axes[0]
    colours = ["tab:blue", "tab:purple", "tab:brown", "tab:olive", "tab:cyan"]
    if not posed:
        ax = axes[0]
        ax.plot([0], [0], "*", color=PAIR_C, ms=14, label="target place")
        for n, (_t, run) in enumerate(legs):
            pts = [polar_to_xy(s.l_mm, s.alpha_deg) for s in run.steps
                   if s.l_mm is not None and s.alpha_deg is not None]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", color=colours[n % 5], ms=4,
                    label="%s: each step's estimate" % run.place)
            for i, p in enumerate(pts):
                ax.annotate(str(i + 1), p, textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x (mm, the target scan's frame)")
        ax.set_ylabel("y (mm)")
        ax.grid(alpha=0.3)
        ax.set_title("%s (no true poses: a real board)" % title, fontsize=10)
        _legend(ax, loc="best")
        fig.tight_layout()
        _save(fig, path)
        return
    last_target = None
    for ax in axes:
        if world is not None:
            _walls(ax, world)
        for n, (target, run) in enumerate(legs):
            colour = colours[n % 5]
            poses = [s.pose for s in run.steps] + ([run.final_pose] if run.final_pose else [])
            xs = [p[0] for p in poses]
            ys = [p[1] for p in poses]
            ax.plot(xs, ys, "o-", color=colour, ms=4, lw=1.2,
                    label="path to %s (true poses)" % run.place)
            ax.quiver(xs, ys, [math.cos(math.radians(p[2])) for p in poses],
                      [math.sin(math.radians(p[2])) for p in poses], color="tab:green",
                      width=0.004, scale=30, label="heading (index mark)" if n == 0 else None)
            txy = target.true_position_mm()
            if txy is not None:
                ax.plot([txy[0]], [txy[1]], "*", color=PAIR_C, ms=14,
                        label="target place" if n == 0 else None)
                ax.annotate(run.place, txy, textcoords="offset points", xytext=(6, -10),
                            fontsize=7, color=PAIR_C)
                last_target = txy
            for s in run.steps:
                if s.l_mm is None or s.alpha_deg is None:
                    continue
                # where this step's estimate puts the target: here − l·u(α), α turned from the
                # target scan's frame into the world's
                vx, vy = polar_to_xy(s.l_mm, world_bearing(target, s.alpha_deg))
                ax.plot([s.pose[0], s.pose[0] - vx], [s.pose[1], s.pose[1] - vy], ":",
                        color=PAIR_C, lw=0.9)
        start = legs[0][1].steps[0].pose if legs and legs[0][1].steps else None
        if start is not None:
            ax.plot([start[0]], [start[1]], "s", color="tab:orange", ms=8, label="start")
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("y (mm)")
        ax.grid(alpha=0.3)
    axes[0].set_title(title, fontsize=10)
    _legend(axes[0], loc="best")
    if last_target is not None:
        axes[1].set_xlim(last_target[0] - zoom_mm, last_target[0] + zoom_mm)
        axes[1].set_ylim(last_target[1] - zoom_mm, last_target[1] + zoom_mm)
    run = legs[-1][1]
    for s in run.steps:  # each scan's pose by its step number
        axes[1].annotate(str(s.step), s.pose[:2], textcoords="offset points", xytext=(4, 4),
                         fontsize=7)
    end = "" if run.final_true_distance_mm is None else \
        ", the robot ends %.0f mm from it" % run.final_true_distance_mm
    axes[1].set_title("within %.0f mm of %s%s (dotted: each step's estimate)"
                      % (zoom_mm, run.place, end), fontsize=9)
    fig.tight_layout()
    _save(fig, path)


# --- homing locate --plot --------------------------------------------------------------------------


def plot_locate(answer, path, title="locate"):
    """The places ``locate`` verified (``answer["candidates"]``): where each lies from here (left,
    polar in the current scan's frame: its home heading and distance; none for a place it cannot
    give a direction to), and each one's score with its support, distance and rotation (right); the
    place named near in red, the others grey."""
    plt = _pyplot()
    fig = plt.figure(figsize=LOCATE_SIZE)
    px = fig.add_subplot(1, 2, 1, projection="polar")
    ax = fig.add_subplot(1, 2, 2)
    cands = list(answer.get("candidates") or [])
    near = answer.get("near")
    colour = {c["name"]: PAIR_C if c["name"] == near else ASIDE_C for c in cands}
    px.plot([0], [0], "s", color=CURRENT_C, ms=8, label="here")
    for c in cands:
        if c.get("home_heading_deg") is None or c.get("l_mm") is None:
            continue
        px.plot([math.radians(c["home_heading_deg"])], [c["l_mm"] / 1000.0], "*",
                color=colour[c["name"]], ms=8 + 14 * max(0.0, min(1.0, c["score"])))
        px.annotate(c["name"], (math.radians(c["home_heading_deg"]), c["l_mm"] / 1000.0),
                    textcoords="offset points", xytext=(6, 4), fontsize=7)
    _quiet_rlabels(px, [c["home_heading_deg"] for c in cands if c.get("home_heading_deg") is not None
                        and c.get("l_mm") is not None])
    px.set_title("where each candidate is from here (m; θ from the index mark)", fontsize=8)
    rows = cands[::-1]
    ax.barh(range(len(rows)), [c["score"] for c in rows], color=[colour[c["name"]] for c in rows])
    ax.set_yticks(range(len(rows)), [c["name"] for c in rows], fontsize=8)
    for y, c in enumerate(rows):
        text = "support %d" % c["support"]
        if c.get("l_mm") is not None:
            text += ", %.2f m" % (c["l_mm"] / 1000.0)
        if c.get("rotation_deg") is not None:
            text += ", turned %.0f°" % (round(c["rotation_deg"]) % 360)
        ax.annotate(text, (c["score"], y), textcoords="offset points", xytext=(4, -3), fontsize=7)
    if not cands:
        ax.text(0.5, 0.5, "no candidate", transform=ax.transAxes, ha="center")
    ax.set_xlim(0, max([c["score"] for c in cands] + [1.0]) * 1.3)
    ax.set_xlabel("score")
    ax.grid(alpha=0.3, axis="x")
    ax.set_title("%s: %s (%d searched, %d verified)" % (
        title, "near %r (red)" % near if near else "no place near: %s" % answer.get("reason", ""),
        answer.get("searched", 0), len(cands)), fontsize=9, loc="left")
    fig.tight_layout()
    _save(fig, path)
