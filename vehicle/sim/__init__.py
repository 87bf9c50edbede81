"""The simulator core the ``sim`` app runs: actuator, plants, noise (§6, §7).

- :mod:`~vehicle.sim.actuator`: the tailcone actuator — limits, rate limit, duct dynamics,
  field faults.
- :mod:`~vehicle.sim.plant`: the nonlinear and the linear plant behind one interface, the
  surface, seeded sensor noise.

May import: :mod:`vehicle.model`, :mod:`vehicle.linear`.
"""
