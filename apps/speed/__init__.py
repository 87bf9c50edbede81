"""Speed controller app: DESIRED_SPEED (m/s) to DESIRED_THRUST (%), with a propeller-model
feed-forward and a PI on NAV_SPEED."""
