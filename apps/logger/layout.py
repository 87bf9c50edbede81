"""Entities, colours and view layout of a run's recording (the thesis's mission plots and a 3-D
view); what each entity holds is described in :mod:`apps.logger.recording`.

One layout for every recording: the logger's live one, ``auv replay``'s conversion of an
``.alog``, and a viewer fed live. :func:`blueprint` takes what is known of the run (the track's
bounds, the variables seen) when it is known, to frame the 3-D view on the track and to show
only the curves that exist; without them the viewer frames the scene itself.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.encodings import TextLogColumn

from bus.logs.rrd.layout import TIMELINE, entity_path

#: Extended configuration as flown: overall length (m) and hull diameter (m), caribou.md §2.
HULL_LENGTH_M = 3.63
HULL_DIAMETER_M = 0.533
#: The helm's step variable (system-identification steps).
STEP_VAR = "SYSID_STEP"

#: Distinct colours (Tableau 10), RGB.
BLUE, ORANGE, GREEN, RED, PURPLE = ((31, 119, 180), (255, 127, 14), (44, 160, 44),
                                    (214, 39, 40), (148, 103, 189))
TRACK_COLOUR = (0, 160, 255)
#: The close-up view's eye: this far behind-right and above the vehicle (world m).
CLOSE_UP_OFFSET = (6.0, -9.0, 4.0)

#: Thesis mission plot: (variable, legend, colour). Depth is added as 10 × NAV_DEPTH.
MISSION_VARS = (
    ("DESIRED_THRUST", "thrust (%)", BLUE),
    ("DESIRED_RUDDER", "rudder (°)", ORANGE),
    ("DESIRED_ELEVATOR", "elevator (°)", GREEN),
)
DEPTH_X10 = "/plots/mission/depth_x10"
STEP_MARKS = "/plots/mission/sysid_step"
#: NAV_HEADING and DESIRED_HEADING as continuous angles (deg; no jump at 0/360°).
HEADING = "/plots/heading/nav"
HEADING_GOAL = "/plots/heading/desired"
#: Changes of the bus's text variables, as "NAME = value (source)" lines.
EVENTS = "/events/log"
VEHICLE = "/world/vehicle"
TRACK = "/world/track"

#: Attitude and rate plots: (entity, legend, colour).
ATTITUDE = ((HEADING, "heading (°, continuous)", BLUE),
            (entity_path("NAV_PITCH"), "pitch (°)", ORANGE),
            (entity_path("NAV_ROLL"), "roll (°)", GREEN))
RATES = ((entity_path("NAV_YAW_RATE"), "yaw rate (°/s)", BLUE),
         (entity_path("NAV_PITCH_RATE"), "pitch rate (°/s)", ORANGE),
         (entity_path("NAV_ROLL_RATE"), "roll rate (°/s)", GREEN))
#: Desired against actual: (title, desired entity, actual entity, the desired variable).
TRACKING = (
    ("heading (°)", HEADING_GOAL, HEADING, "DESIRED_HEADING"),
    ("depth (m)", entity_path("DESIRED_DEPTH"), entity_path("NAV_DEPTH"), "DESIRED_DEPTH"),
    ("pitch (°)", entity_path("DESIRED_PITCH"), entity_path("NAV_PITCH"), "DESIRED_PITCH"),
    ("speed (m/s)", entity_path("DESIRED_SPEED"), entity_path("NAV_SPEED"), "DESIRED_SPEED"),
)


def _line(name: str, colour: tuple, width: float = 1.5) -> rr.SeriesLines:
    return rr.SeriesLines(names=[name], colors=[colour], widths=[width])


def _plot(name: str, series: Iterable[tuple[str, rr.AsComponents]]) -> rrb.TimeSeriesView:
    """A plot of the whole run (x axis from the first to the last sample)."""
    series = list(series)
    whole = rrb.TimeRange(start=rrb.TimeRangeBoundary.infinite(),
                          end=rrb.TimeRangeBoundary.infinite())
    return rrb.TimeSeriesView(origin="/", contents=[p for p, _ in series], name=name,
                              overrides=dict(series), axis_x=rrb.TimeAxis(view_range=whole),
                              plot_legend=rrb.PlotLegend(corner="RightBottom"))


def eye_for(lo: np.ndarray, hi: np.ndarray) -> rrb.EyeControls3D:
    """An orbital eye that frames the box ``lo``–``hi`` (world m, ENU): from above and across
    its longer horizontal side (from the south for a track running east–west), far enough
    for that side to fit a view about as wide as it is high."""
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    centre = 0.5 * (lo + hi)
    ex, ey = hi[:2] - lo[:2]
    across = np.array([0.15, -1.0, 0.0]) if ex >= ey else np.array([1.0, 0.15, 0.0])
    direction = across / np.linalg.norm(across) + np.array([0.0, 0.0, 0.9])
    size = max(float(ex), float(ey), HULL_LENGTH_M * 6)
    pos = centre + direction / np.linalg.norm(direction) * 1.5 * size
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=pos.tolist(),
                             look_target=centre.tolist(), eye_up=[0.0, 0.0, 1.0])


def close_up(at: np.ndarray | None) -> rrb.EyeControls3D:
    """An eye that follows the vehicle, :data:`CLOSE_UP_OFFSET` from it (placed at ``at``,
    world m, when known)."""
    if at is None:
        return rrb.EyeControls3D(tracking_entity=VEHICLE, eye_up=[0.0, 0.0, 1.0])
    at = np.asarray(at, float)
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, tracking_entity=VEHICLE,
                             position=(at + CLOSE_UP_OFFSET).tolist(), look_target=at.tolist(),
                             eye_up=[0.0, 0.0, 1.0])


def blueprint(track_bounds: tuple | None = None, names: Iterable[str] | None = None,
              vehicle_at: np.ndarray | None = None) -> rrb.Blueprint:
    """The run layout: 3-D view and events beside tabs of the thesis's plots, on ``sim_time``.

    Parameters
    ----------
    track_bounds : (lo, hi), optional
        The track's bounding box (world m): the 3-D view is framed on it.
    names : iterable of str, optional
        The variables of the run: a desired-speed curve is shown only if ``DESIRED_SPEED`` is
        among them (all are shown when not given).
    vehicle_at : numpy.ndarray, shape (3,), optional
        The vehicle's last position (world m), where the close-up view starts.
    """
    names = None if names is None else set(names)
    v = entity_path
    mission = _plot("Mission: thrust %, rudder °, elevator °, depth × 10 m",
                    [(v(n), _line(label, colour)) for n, label, colour in MISSION_VARS]
                    + [(DEPTH_X10, _line("depth × 10 (m)", PURPLE)),
                       (STEP_MARKS, rr.SeriesPoints(names=[STEP_VAR], colors=[RED],
                                                    markers=["diamond"], marker_sizes=[6.0]))])
    attitude = rrb.Vertical(*(_plot(label, [(p, _line(label, c))]) for p, label, c in ATTITUDE),
                            name="Attitude")
    rates = rrb.Vertical(*(_plot(label, [(p, _line(label, c))]) for p, label, c in RATES),
                         name="Rates")
    cells = []
    for title, desired, actual, var in TRACKING:
        series = [(actual, _line("actual", BLUE))]
        if names is None or var in names:
            series.insert(0, (desired, _line("desired", ORANGE, 2.0)))
            title = f"{title}: desired vs actual"
        cells.append(_plot(title, series))
    tracking = rrb.Grid(*cells, name="Desired vs actual")
    upto_cursor = rrb.VisibleTimeRange(TIMELINE, start=rrb.TimeRangeBoundary.infinite(),
                                       end=rrb.TimeRangeBoundary.cursor_relative())
    world = rrb.Spatial3DView(origin="/world", name="Track", time_ranges=upto_cursor,
                              eye_controls=None if track_bounds is None else
                              eye_for(*track_bounds))
    vehicle = rrb.Spatial3DView(origin="/world", name="Vehicle (true scale)",
                                time_ranges=upto_cursor, eye_controls=close_up(vehicle_at))
    hidden = [TextLogColumn(k, visible=False) for k in ("EntityPath", "LogLevel")]
    events = rrb.TextLogView(origin="/", contents=[f"{EVENTS}"], name="Events",
                             columns=rrb.TextLogColumns(text_log_columns=[
                                 *hidden, TextLogColumn("Body")]))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(rrb.Horizontal(world, vehicle, column_shares=[3, 2]), events,
                         row_shares=[3, 2]),
            rrb.Tabs(mission, attitude, rates, tracking),
            column_shares=[2, 3],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="following"),
    )
