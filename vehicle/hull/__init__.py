"""A vehicle from its hull geometry (thesis ch. 4): what ``auv model derive`` computes.

- :mod:`~vehicle.hull.geometry`: the Series 58 Gertler profile with a cylindrical mid-body.
- :mod:`~vehicle.hull.added_mass`: added mass by Lamb/Blevins and strip theory (§4.3).
- :mod:`~vehicle.hull.coeffs`: the nonlinear hydrodynamic coefficients, each with its formula
  as a :class:`~vehicle.hull.terms.Term`; :mod:`~vehicle.hull.body` the body lift and moment,
  :mod:`~vehicle.hull.roll` the roll damping added to T4.5.
- :mod:`~vehicle.hull.tailcone`: the ducted tailcone's geometry and duct terms (§4.5).
- :mod:`~vehicle.hull.derive`: a complete vehicle description and its vehicle file.

May import: :mod:`vehicle.model`, :mod:`vehicle.linear`.
"""
