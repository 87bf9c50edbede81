"""The vehicle itself: parameters, frames, 6-DOF dynamics, propulsion, integration.

- :mod:`~vehicle.model.params`: the typed vehicle description (frozen dataclasses).
- :mod:`~vehicle.model.files`: vehicle files — loading by name or path, editing sets, dumping.
- :mod:`~vehicle.model.yamlfile`: the line-aware YAML machinery behind the vehicle files;
  :mod:`~vehicle.model.yamledit`: single values rewritten in place (a batch's perturbed copies).
- :mod:`~vehicle.model.frames`: rotations, Euler rates, angle wrapping, model ↔ bus conventions.
- :mod:`~vehicle.model.dynamics`: the nonlinear equations of motion (§6.1).
- :mod:`~vehicle.model.propulsion`: propeller thrust and the vectored duct (§3.5, §4.5).
- :mod:`~vehicle.model.integrate`: fixed-step RK4, single and batched.
- ``vehicles/*.yaml``: the packaged vehicle files (``caribou_extended``, ``caribou_short``).

May import: numpy, scipy, yaml; nothing else of :mod:`vehicle`.
"""
