"""Pictures of the arm: pose in 3D, its motion as an animated GIF, pressure-angle curves,
workspace cone and boundary.

Matplotlib with the Agg backend (no display needed); every function writes one file (PNG,
or GIF for animate_arm) and returns its path.
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..errors import InputError  # noqa: E402
from .kinematics import arc_position, arc_rotation, chain  # noqa: E402

_PAM_COLOURS = ("tab:red", "tab:green", "tab:blue")
_SAMPLES = 25

IMAGE_SUFFIXES = (".png", ".pdf", ".svg", ".jpg", ".jpeg")
"""File endings of the pictures these functions write (matplotlib picks the format by them)."""


def check_image_path(path, field: str = "path") -> Path:
    """path as a Path, refused unless it ends in one of IMAGE_SUFFIXES and is not a folder.

    Called before a picture is computed, so that a wrong name costs no work: matplotlib
    would only refuse it (with a traceback) after the whole computation.
    """
    path = Path(path)
    if path.is_dir():
        raise InputError(field, str(path), "a picture file name (this is a folder)")
    if path.suffix.lower() not in IMAGE_SUFFIXES:
        raise InputError(field, str(path), f"a picture file ending in {', '.join(IMAGE_SUFFIXES)}")
    return path


def arm_geometry(description, q, samples: int = _SAMPLES) -> dict:
    """Polylines of the pose q: backbone and PAMs per section, dividers (world frame, m).

    Each PAM runs at its attachment radius and angle in the arc frame along s (Seed Eqs.
    6.1-6.2, 6.15); returns {"backbones": [...], "pams": [[3 lines] per section],
    "dividers": [(start, end)]}, every line an array (samples, 3).
    """
    s_values = np.linspace(0.0, 1.0, samples)
    backbones, pams, dividers = [], [], []
    for section, pose in zip(description.sections, chain(description, q)):
        bx, by = pose.bending
        base, frame = np.asarray(pose.base).ravel(), np.asarray(pose.base_rotation)
        local = [arc_position(pose.h, bx, by, s) for s in s_values]
        rotations = [arc_rotation(bx, by, s) for s in s_values]
        backbones.append(np.array([base + frame @ p for p in local]))
        lines = []
        for angle in section.pam_angles:
            offset = section.radius * np.array([np.cos(angle), np.sin(angle), 0.0])
            lines.append(np.array([base + frame @ (p + R @ offset)
                                   for p, R in zip(local, rotations)]))
        pams.append(lines)
        dividers.append((np.asarray(pose.bend_end).ravel(), np.asarray(pose.end).ravel()))
    return {"backbones": backbones, "pams": pams, "dividers": dividers}


def _equal_axes_3d(ax, points):
    """Same scale on the three axes around the given points."""
    points = np.asarray(points).reshape(-1, 3)
    centre = 0.5 * (points.max(axis=0) + points.min(axis=0))
    half = 0.5 * max(np.ptp(points, axis=0).max(), 1e-3)
    for set_lim, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        set_lim(c - half, c + half)


def _arm_artists(ax, geometry):
    """Line artists of one pose (backbones, PAMs coloured by index, dividers), in the order
    _arm_lines gives their points."""
    artists = []
    for i, (backbone, lines) in enumerate(zip(geometry["backbones"], geometry["pams"])):
        artists += ax.plot(*backbone.T, color="0.4", lw=1, ls="--")
        for j, line in enumerate(lines):
            artists += ax.plot(*line.T, color=_PAM_COLOURS[j], lw=2.5,
                               label=f"PAM {j + 1}" if i == 0 else None)
    for start, end in geometry["dividers"]:
        artists += ax.plot(*np.vstack([start, end]).T, color="k", lw=6, solid_capstyle="butt")
    return artists


def _arm_lines(geometry):
    """The points of each artist of _arm_artists, arrays (k, 3)."""
    lines = []
    for backbone, pams in zip(geometry["backbones"], geometry["pams"]):
        lines += [backbone, *pams]
    return lines + [np.vstack(divider) for divider in geometry["dividers"]]


def _arm_axes(ax, points, title):
    """Equal scale around the points, z down (the arm hangs), labels, legend."""
    _equal_axes_3d(ax, points)
    ax.invert_zaxis()
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m), gravity +z")
    ax.set_title(title)
    ax.legend(loc="upper left")


def plot_arm(description, q, path, title="Arm pose"):
    """3D picture of the pose q: backbone, PAMs coloured by index, dividers; z down (hanging)."""
    geometry = arm_geometry(description, q)
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    _arm_artists(ax, geometry)
    _arm_axes(ax, np.vstack([np.vstack(lines) for lines in geometry["pams"]]), title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def animate_arm(description, times, qs, path, title="Arm motion", fps=10.0):
    """GIF of the poses qs (one row of PAM length changes per frame) at the given times,
    played at fps frames per second; the axes hold every frame's pose."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    geometries = [arm_geometry(description, q) for q in qs]
    fig = plt.figure(figsize=(6, 6))
    ax = fig.add_subplot(projection="3d")
    artists = _arm_artists(ax, geometries[0])
    _arm_axes(ax, np.vstack([np.vstack(_arm_lines(g)) for g in geometries]), title)
    clock = ax.text2D(0.98, 0.02, "", transform=ax.transAxes, ha="right")

    def show(frame):
        for artist, line in zip(artists, _arm_lines(geometries[frame])):
            artist.set_data_3d(*line.T)
        clock.set_text(f"t = {times[frame]:.2f} s")
        return [*artists, clock]

    animation = FuncAnimation(fig, show, frames=len(geometries))
    animation.save(path, writer=PillowWriter(fps=fps), dpi=80)
    plt.close(fig)
    return path


def plot_pressure_angle(curves, path, title="Pressure vs bending angle"):
    """Pressure (kPa) against bending angle (deg): curves is a pandas DataFrame with columns
    load_g, ossicles, theta_deg, pressure_kPa; solid = ossicles, dashed = none (Fig. 5.8)."""
    fig, ax = plt.subplots(figsize=(7, 5))
    loads = sorted(curves["load_g"].unique())
    colours = plt.cm.viridis(np.linspace(0.0, 0.95, len(loads)))
    for load, colour in zip(loads, colours):
        for ossicles, style in ((True, "-"), (False, "--")):
            part = curves[(curves["load_g"] == load) & (curves["ossicles"] == ossicles)]
            if len(part):
                ax.plot(part["theta_deg"], part["pressure_kPa"], style, color=colour,
                        label=f"{load:g} g" if ossicles else None)
    ax.set_xlabel("bending angle (deg)")
    ax.set_ylabel("gauge pressure (kPa)")
    ax.set_title(title + " (solid: ossicles, dashed: none)")
    ax.grid(alpha=0.3)
    ax.legend(title="added load", fontsize=8, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_workspace(workspaces, path, title="Workspace"):
    """Tip traces in 3D (the cone of Fig. 6.9) and planar boundaries (Fig. 6.10) of workspaces."""
    workspaces = list(workspaces)
    fig = plt.figure(figsize=(5 * len(workspaces), 9))
    for k, ws in enumerate(workspaces):
        label = f"{ws.payload * 1e3:g} g, {'ossicles' if ws.ossicles else 'no ossicles'}"
        ax = fig.add_subplot(2, len(workspaces), k + 1, projection="3d")
        for trace in ws.traces.values():
            ax.plot(*np.asarray(trace).T, lw=0.8)
        _equal_axes_3d(ax, ws.points)
        ax.invert_zaxis()
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax2 = fig.add_subplot(2, len(workspaces), len(workspaces) + k + 1)
        ax2.plot(*ws.planar.T, ".", ms=2, color="tab:blue")
        if not ws.region.is_empty:
            boundary = np.asarray(ws.region.exterior.coords)
            ax2.plot(*boundary.T, color="tab:red", lw=1.5)
        ax2.set_aspect("equal")
        ax2.set_title(f"area {ws.area * 1e4:.1f} cm^2", fontsize=9)
        ax2.set_xlabel("plane axis 1 (m)")
        ax2.set_ylabel("plane axis 2 (m)")
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_area_ratio(table, path):
    """Bounded workspace areas with and without ossicles and their ratio against load (Fig. 6.11)."""
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    loads = np.asarray(table["load_g"])
    ax1.plot(loads, np.asarray(table["area_ossicles_cm2"]), "o-", label="ossicles")
    ax1.plot(loads, np.asarray(table["area_none_cm2"]), "s--", label="no ossicles")
    ax1.set_xlabel("tip load (g)")
    ax1.set_ylabel("bounded area (cm^2)")
    ax1.legend()
    ax2.plot(loads, np.asarray(table["ratio"]), "o-")
    ax2.axhline(1.0, color="0.5", lw=0.8)
    ax2.set_xlabel("tip load (g)")
    ax2.set_ylabel("area ratio ossicles / none")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
