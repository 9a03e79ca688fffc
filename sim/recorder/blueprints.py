"""Viewer layouts (rerun blueprints) for the testbed's recordings, and the check that each view of
a layout has something to draw.

A rerun time-series view plots against the viewer's *active* timeline: a layout therefore says
which timeline it opens on (``timeline``), and every plot of it must have data on that timeline
(curves over training samples, epochs or training-set sizes live on their own integer timelines,
``samples``, ``epoch``, ``train_size``, ``round``). :func:`views_without_data` checks that on a
recording read back with :func:`sim.recorder.read_recording`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import rerun.blueprint as rrb

from .timelines import SIM_TIMELINE

DEFAULT_IMAGE_PATHS = ("sensors/rgb", "sensors/depth", "sensors/vision")

# Where the 3D view's eye sits relative to the scene's bounding box: along this direction from the
# box centre (front, left, above: the robots face +x), at this many box radii. Seen from there, the
# robot and its props fill most of the view.
_EYE_DIRECTION = np.array([1.0, 0.7, 0.6])
_EYE_DISTANCE_RADII = 2.2


def _eye_for(bounds: tuple[np.ndarray, np.ndarray]) -> Any:
    lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
    centre = 0.5 * (lo + hi)
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 0.05)
    direction = _EYE_DIRECTION / np.linalg.norm(_EYE_DIRECTION)
    return rrb.EyeControls3D(position=centre + _EYE_DISTANCE_RADII * radius * direction, look_target=centre,
                             eye_up=[0.0, 0.0, 1.0])


def _image_view(entry: str | Mapping[str, Any]) -> Any:
    if isinstance(entry, str):
        return rrb.Spatial2DView(origin=entry, name=entry.rsplit("/", 1)[-1])
    origin = str(entry["origin"]).strip("/")
    contents = [f"+ /{str(p).strip('/')}" for p in entry.get("paths", [f"{origin}/**"])]
    kwargs: dict[str, Any] = {}
    if "size_px" in entry:  # the camera image's frame, for views of image points without the image
        width, height = entry["size_px"]
        kwargs["visual_bounds"] = rrb.VisualBounds2D(x_range=[0.0, float(width)], y_range=[0.0, float(height)])
    if entry.get("history"):  # every row up to the time cursor, not only the latest: a path
        kwargs["time_ranges"] = [rrb.VisibleTimeRange(entry.get("timeline", SIM_TIMELINE),
                                                      start=rrb.TimeRangeBoundary.infinite(),
                                                      end=rrb.TimeRangeBoundary.cursor_relative())]
    return rrb.Spatial2DView(origin=origin, contents=contents, name=entry.get("name", origin), **kwargs)


def _stack(views: list[Any], line: type) -> Any:
    """Up to three views side by side in one line (a grid would leave an empty cell for three),
    more in a grid."""
    if len(views) == 1:
        return views[0]
    return line(*views) if len(views) <= 3 else rrb.Grid(*views)


def blueprint_for(
    plots: Sequence[str | Mapping[str, Any]] = (),
    images: Sequence[str | Mapping[str, Any]] = DEFAULT_IMAGE_PATHS,
    world: str | None = "world",
    text_logs: Sequence[str] = (),
    bar_charts: Sequence[str | Mapping[str, Any]] = (),
    timeline: str = SIM_TIMELINE,
    world_bounds: tuple[np.ndarray, np.ndarray] | None = None,
    world_name: str = "3D scene",
) -> rrb.Blueprint:
    """A viewer layout: the 3D ``world`` on the left, camera images top right, plots below.

    ``plots`` entries are either an entity path (one time-series view of that subtree, named by
    the path) or a mapping ``{"name": str, "paths": [str, ...]}`` (one view over the subtrees of
    several paths). ``images`` entries are an entity path or ``{"name", "origin", "paths"}`` (a 2-D
    view of those entities in ``origin``'s pixel frame, e.g. a camera image with points over it);
    ``bar_charts`` an entity path or ``{"name", "path"}``. The viewer opens on ``timeline``.
    ``world_bounds`` (see ``Recorder.world_bounds_m``) frames the 3D view on the robot and its
    props. Empty groups are left out.

    >>> bp = blueprint_for(plots=["metrics/aer", {"name": "F/T", "paths": ["sensors/wrench"]}])
    >>> isinstance(bp, rrb.Blueprint)
    True
    """
    right: list[Any] = [_image_view(p) for p in images]
    for entry in bar_charts:
        path, name = (entry, entry) if isinstance(entry, str) else (entry["path"], entry.get("name", entry["path"]))
        right.append(rrb.BarChartView(origin=str(path).strip("/"), name=name))
    right += [rrb.TextLogView(origin=p, name=p) for p in text_logs]
    plot_views: list[Any] = []
    for entry in plots:
        if isinstance(entry, str):
            plot_views.append(rrb.TimeSeriesView(origin=entry, name=entry))
            continue
        paths = [str(p).strip("/") for p in entry["paths"]]
        contents = [f"+ /{p}/**" for p in paths]
        plot_views.append(rrb.TimeSeriesView(origin="/", contents=contents, name=entry.get("name", paths[0])))

    top: list[Any] = []
    if world is not None:
        kwargs = {"eye_controls": _eye_for(world_bounds)} if world_bounds is not None else {}
        top.append(rrb.Spatial3DView(origin=world, name=world_name, **kwargs))
    if right:
        top.append(_stack(right, rrb.Vertical))
    rows: list[Any] = []
    if top:
        rows.append(rrb.Horizontal(*top, column_shares=[2, 1][: len(top)]) if len(top) > 1 else top[0])
    if plot_views:
        rows.append(_stack(plot_views, rrb.Horizontal))
    if not rows:
        raise ValueError("blueprint_for needs at least one of world, images, plots, text_logs, bar_charts")
    layout = rrb.Vertical(*rows, row_shares=[3, 2][: len(rows)]) if len(rows) > 1 else rows[0]
    return rrb.Blueprint(layout, rrb.TimePanel(timeline=timeline), collapse_panels=False)


def grasp_blueprint(pads: Sequence[str], world_bounds: tuple[np.ndarray, np.ndarray] | None = None,
                    phase_log: str = "sensors/grasp/phase") -> rrb.Blueprint:
    """The layout of one watched grasp (``testbed grasp``), on ``sim_time``.

    Top: the hand and the object in 3D (framed on ``world_bounds``) beside the Kinect's RGB and depth
    frames. Middle: each pad's taxels as a heat map (``sensors/tactile/<pad>``) and the phases' text log.
    Bottom: the summed taxel readings per pad against the true contact force on its link, the finger
    joint angles, the finger servos' torques.
    """
    eye = {"eye_controls": _eye_for(world_bounds)} if world_bounds is not None else {}
    top = rrb.Horizontal(
        rrb.Spatial3DView(origin="world", name="hand and object (3D)", **eye),
        rrb.Vertical(rrb.Spatial2DView(origin="sensors/rgb", name="Kinect RGB"),
                     rrb.Spatial2DView(origin="sensors/depth", name="Kinect depth (m)")),
        column_shares=[2, 1])
    middle = rrb.Horizontal(
        *[rrb.Spatial2DView(origin=f"sensors/tactile/{pad}", name=f"taxels {pad} (0-1 N)") for pad in pads],
        rrb.TextLogView(origin=phase_log, name="phases"), column_shares=[2] * len(pads) + [3])
    bottom = rrb.Horizontal(
        rrb.TimeSeriesView(origin="/",
                           contents=["+ /sensors/tactile/pad_sum_n/**", "+ /metrics/grasp/contact_force_n/**"],
                           name="force per pad: taxels vs contact (N)"),
        rrb.TimeSeriesView(origin="/", contents=["+ /sensors/proprio/q/**", "+ /sensors/grasp/phase_index/**"],
                           name="finger joints (rad), phase"),
        rrb.TimeSeriesView(origin="sensors/proprio/effort_nm", name="finger servo torques (N m)"))
    layout = rrb.Vertical(top, middle, bottom, row_shares=[5, 2, 3])
    return rrb.Blueprint(layout, rrb.TimePanel(timeline=SIM_TIMELINE), collapse_panels=False)


# ----------------------------------------------------------------------------------------------
# What each view shows
# ----------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ViewInfo:
    """One view of a layout: its class (``TimeSeriesView``...), title, origin and contents."""

    kind: str
    name: str
    origin: str
    contents: tuple[str, ...]


# What a view of each class draws (rerun component names as read back by read_recording).
_DRAWN_BY = {
    "TimeSeriesView": ("Scalars:scalars",),
    "BarChartView": ("BarChart:values",),
    "Spatial2DView": ("Image:buffer", "DepthImage:buffer", "SegmentationImage:buffer", "Points2D:positions"),
    "TextLogView": ("TextLog:text",),
}


def blueprint_views(blueprint: rrb.Blueprint) -> list[ViewInfo]:
    """The views of ``blueprint`` in layout order."""
    out: list[ViewInfo] = []

    def walk(node: Any) -> None:
        if hasattr(node, "origin"):
            contents = node.contents
            contents = (contents,) if isinstance(contents, str) else tuple(str(c) for c in contents)
            out.append(ViewInfo(type(node).__name__, str(node.name), str(node.origin).strip("/"), contents))
            return
        for child in getattr(node, "contents", ()) or ():
            walk(child)

    walk(blueprint.root_container)
    return out


def blueprint_timeline(blueprint: rrb.Blueprint) -> str:
    """The timeline the layout opens on (``sim_time`` when it names none)."""
    panel = getattr(blueprint, "time_panel", None)
    return str(getattr(panel, "timeline", None) or SIM_TIMELINE)


def _matches(view: ViewInfo, entity: str) -> bool:
    """Whether ``entity`` is in ``view``: rerun's query rules for ``+``/``-`` lines, ``/**``
    subtrees and ``$origin``; the last matching rule wins, exclusions over inclusions."""
    included = excluded = False
    for rule in view.contents:
        for line in rule.splitlines():
            line = line.strip()
            if not line:
                continue
            sign, expr = (line[0], line[1:].strip()) if line[0] in "+-" else ("+", line)
            expr = expr.replace("$origin", "/" + view.origin).strip("/")
            if expr.endswith("**"):
                base = expr[:-2].rstrip("/")
                hit = base == "" or entity == base or entity.startswith(base + "/")
            else:
                hit = entity == expr
            if hit:
                if sign == "-":
                    excluded = True
                else:
                    included = True
    return included and not excluded


def views_without_data(blueprint: rrb.Blueprint, logs: Mapping[str, Any]) -> list[str]:
    """Views of ``blueprint`` that would open empty on the recording ``logs`` (from
    ``read_recording``): one message per such view, naming what it matches and why nothing of it
    draws on the layout's timeline. 3D views are checked for any geometry at all."""
    timeline = blueprint_timeline(blueprint)
    problems = []
    for view in blueprint_views(blueprint):
        entities = [e for e in logs if _matches(view, e)]
        if view.kind == "Spatial3DView":
            if not any(logs[e].static or logs[e].timelines for e in entities):
                problems.append(f"{view.kind} {view.name!r}: no entity under {view.origin!r}")
            continue
        wanted = _DRAWN_BY.get(view.kind)
        if wanted is None:
            continue
        drawn = [e for e in entities if any(logs[e].rows_with(c, timeline) for c in wanted)]
        if not drawn:
            have = {e: sorted(logs[e].timelines) for e in entities}
            problems.append(f"{view.kind} {view.name!r} on timeline {timeline!r}: none of {have or 'no entities'} "
                            f"has {' or '.join(wanted)} rows there")
    return problems
