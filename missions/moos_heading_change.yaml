# A MOOS client flies the Caribou: something in a MOOS community (pHelmIvP, or libMOOS's own
# moos-client) posts DESIRED_HEADING, DESIRED_DEPTH and DESIRED_THRUST to its MOOSDB; the MOOS
# bridge brings them into this community (and takes NAV_* to the MOOSDB for pMarineViewer and
# pLogger); the helm's external leg leaves the goals to them and keeps its safety (stale goals
# or navigation, or a goal beyond max_depth_m: all-stop); our heading, pitch and depth loops
# fly them. Start a MOOSDB (port 9000) and the client first, e.g.
#   MOOSDB &
#   moos-client --rate 10 --seconds 600 --post DESIRED_HEADING=300 --post DESIRED_DEPTH=5 \
#               --post DESIRED_THRUST=58
#   auv launch moos_heading_change            (-D apps.moosbridge.server=HOST:PORT)
# A MOOSDB has no lockstep clock: the mission runs in real time (--warp N for faster).
extends: _base.yaml
name: moos_heading_change
description: the goals from a MOOS client through the MOOS bridge (e.g. 280 -> 300 deg, 4 -> 5 m)
gains: B                            # its integral limits trim the -6 deg rudder offset (T10.1)
clock: {mode: real, warp: 1}
timeout_s: 400
apps:
  moosbridge:
    server: 127.0.0.1:9000
    to_moos: [NAV_*]
    from_moos: [DESIRED_HEADING, DESIRED_DEPTH, DESIRED_THRUST]
  helm:
    required_apps: [sim, heading, pitch, depth, moosbridge]
    plan:
      - {leg: external, duration_s: 240, stale_s: 2.0}
