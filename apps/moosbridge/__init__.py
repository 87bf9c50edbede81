"""The MOOS bridge: this community and a MOOS community (a MOOSDB) exchange chosen variables.

``app.py`` the app (config, interface, the relay both ways), ``routes.py`` the routes,
renaming and time mapping (pure); ``auv bench moos`` is :mod:`apps.bench.moos`. The MOOS
protocol itself is in :mod:`bus.moos`.
"""
