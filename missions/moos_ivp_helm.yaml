# pHelmIvP flies the Caribou: a MOOS-IvP community (docs/moos/caribou.moos and caribou.bhv:
# pHelmIvP with BHV_ConstantDepth/Heading/Speed, pNodeReporter, pLogger) posts DESIRED_HEADING
# (deg), DESIRED_DEPTH (m) and DESIRED_SPEED (m/s); the bridge brings them here, our speed loop
# turns the speed into thrust (no pMarinePID on the MOOS side), our heading/pitch/depth loops
# fly the rest, and the helm's external leg keeps the safety. NAV_* go to the MOOSDB with
# NAV_LAT/NAV_LONG from the datum below, so pNodeReporter's NODE_REPORT_LOCAL carries LAT/LON.
#   pAntler docs/moos/caribou.moos &      (cd docs/moos first: it reads caribou.bhv)
#   auv launch moos_ivp_helm              (-D apps.moosbridge.server=HOST:PORT)
extends: _base.yaml
name: moos_ivp_helm
description: pHelmIvP's depth, heading and speed through the MOOS bridge (5 m, 300 deg, 1.5 m/s)
gains: B                            # its integral limits trim the -6 deg rudder offset (T10.1)
clock: {mode: real, warp: 1}
timeout_s: 400
lat_origin: 42.358456               # = LatOrigin / LongOrigin of the .moos file
long_origin: -71.087589
apps:
  moosbridge:
    server: 127.0.0.1:9000
    to_moos: [NAV_*]
    from_moos: [DESIRED_HEADING, DESIRED_DEPTH, DESIRED_SPEED]
  speed: {}
  helm:
    required_apps: [sim, heading, pitch, depth, speed, moosbridge]
    plan:
      - {leg: external, duration_s: 240, stale_s: 2.0, wait_s: 10}
