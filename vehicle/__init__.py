"""Pure numerical code for the Caribou AUV. No bus, no processes: time and state are arguments.

Subpackages, in the order they may import each other (a package imports only those above it;
``tests/test_layering.py`` checks this):

- :mod:`vehicle.model`: the vehicle — parameters and vehicle files, frames and the model ↔ bus
  conversion, the 6-DOF dynamics, propulsion, the RK4 integrator.
- :mod:`vehicle.linear`: the linear plane models (§5), their build-up from the nonlinear model,
  numerical linearisation, transfer functions and small LTI helpers.
- :mod:`vehicle.sim`: the simulator core — tailcone actuator, the nonlinear and linear plants,
  sensor noise, ``auv bench sim``.
- :mod:`vehicle.hull`: hull geometry and the chapter-4 formulas behind ``auv model derive``.
- :mod:`vehicle.control`: the control laws (§8) the apps run and the design tools analyse.
- :mod:`vehicle.sysid`: identification of the plane models from recorded step missions.
- :mod:`vehicle.plotting`: the matplotlib guard every figure writer uses (files only, optional).
- :mod:`vehicle.design`: closed-loop analysis, the gain tuner, the sampled-loop model and the
  numerical steps of forward design.
"""
