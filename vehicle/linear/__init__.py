"""Linear models of the Caribou (§5): plane models, their build-up, numerical linearisation.

- :mod:`~vehicle.linear.plane`: yaw, pitch and depth plane state spaces and transfer functions.
- :mod:`~vehicle.linear.buildup`: the analytic build-up of the linear coefficients (T5.3/T5.4).
- :mod:`~vehicle.linear.numeric`: numerical linearisation of :mod:`vehicle.model.dynamics`.
- :mod:`~vehicle.linear.tf`: SISO transfer functions as polynomial pairs.
- :mod:`~vehicle.linear.lti`: ``tf2ss``, zero-order hold and ``expm`` in plain numpy.

May import: :mod:`vehicle.model`.
"""
