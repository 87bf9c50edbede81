"""Entities and view layout of a run's recording (the thesis's mission plots and a 3-D view);
what each entity holds is described in :mod:`apps.logger.recording`."""

from __future__ import annotations

import rerun.blueprint as rrb

from bus.logs.rrd.layout import TIMELINE, entity_path

#: Extended configuration as flown: overall length (m) and hull diameter (m), caribou.md §2.
HULL_LENGTH_M = 3.63
HULL_DIAMETER_M = 0.533
#: The helm's step variable (system-identification steps).
STEP_VAR = "SYSID_STEP"
#: Thesis mission plot: (variable, legend). Depth is added as 10 × NAV_DEPTH.
MISSION_VARS = (
    ("DESIRED_THRUST", "thrust (%)"),
    ("DESIRED_RUDDER", "rudder (°)"),
    ("DESIRED_ELEVATOR", "elevator (°)"),
)
ATTITUDE_VARS = (("NAV_HEADING", "yaw"), ("NAV_PITCH", "pitch"), ("NAV_ROLL", "roll"))
#: Angular rates (deg/s); names assumed to be posted by the simulator.
RATE_VARS = (("NAV_YAW_RATE", "yaw rate"), ("NAV_PITCH_RATE", "pitch"), ("NAV_ROLL_RATE", "roll"))
#: Desired against actual: (title, desired, actual).
TRACKING = (
    ("heading (°)", "DESIRED_HEADING", "NAV_HEADING"),
    ("depth (m)", "DESIRED_DEPTH", "NAV_DEPTH"),
    ("pitch (°)", "DESIRED_PITCH", "NAV_PITCH"),
    ("speed (m/s)", "DESIRED_SPEED", "NAV_SPEED"),
)
DEPTH_X10 = "/plots/mission/depth_x10"
STEP_MARKS = "/plots/mission/sysid_step"
STEP_EVENTS = "/events/SYSID_STEP"
VEHICLE = "/world/vehicle"
TRACK = "/world/track"


def blueprint() -> rrb.Blueprint:
    """The run layout: 3-D view beside tabs of the thesis's plots, on ``sim_time``."""

    def plot(name: str, names: list[str]) -> rrb.TimeSeriesView:
        return rrb.TimeSeriesView(origin="/", contents=names, name=name)

    v = entity_path
    mission = plot("Mission: thrust %, rudder °, elevator °, depth×10 m",
                   [v(n) for n, _ in MISSION_VARS] + [DEPTH_X10, STEP_MARKS])
    attitude = rrb.Vertical(*(plot(f"{label} (°)", [v(n)]) for n, label in ATTITUDE_VARS),
                            name="Yaw, pitch, roll")
    rates = rrb.Vertical(*(plot(f"{label} (°/s)", [v(n)]) for n, label in RATE_VARS),
                         name="Rates")
    tracking = rrb.Grid(*(plot(f"{t}: desired vs actual", [v(d), v(a)]) for t, d, a in TRACKING),
                        name="Desired vs actual")
    world = rrb.Spatial3DView(
        origin="/world",
        name="Vehicle and track",
        time_ranges=rrb.VisibleTimeRange(
            TIMELINE,
            start=rrb.TimeRangeBoundary.infinite(),
            end=rrb.TimeRangeBoundary.cursor_relative(),
        ),
    )
    events = rrb.TextLogView(origin="/", contents=["/events/**", "/vars/**"], name="Events")
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(world, events, row_shares=[3, 1]),
            rrb.Tabs(mission, attitude, rates, tracking),
            column_shares=[2, 3],
        ),
        rrb.TimePanel(timeline=TIMELINE),
        collapse_panels=False,
    )
