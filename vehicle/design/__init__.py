"""Controller design: closed-loop analysis, the gain tuner, the sampled loop, forward design.

- :mod:`~vehicle.design.analysis`: poles, damping, bandwidth and margins of one gain set (§8).
- :mod:`~vehicle.design.polys`: fast loop polynomials, poles, grid margins for the tuner.
- :mod:`~vehicle.design.responses`: step, disturbance and trim responses for the tuner.
- :mod:`~vehicle.design.trim`: the integral term a trim needs.
- :mod:`~vehicle.design.goals`: the tuner's goals, search ranges and requirements.
- :mod:`~vehicle.design.objective`: the tuner's loop models and score.
- :mod:`~vehicle.design.search`: the tuner's staged search.
- :mod:`~vehicle.design.robust`: speed sets and the robustness report.
- :mod:`~vehicle.design.sampled`: the 10 Hz loop's tick delays (Padé) for the tuner.
- :mod:`~vehicle.design.performance`: closed-loop figures from recorded arrays.
- :mod:`~vehicle.design.flown`: a flown mission's legs, error statistics, goal changes and
  settling bands.
- :mod:`~vehicle.design.forward`: the numerical steps of ``auv forward-design``.

May import: :mod:`vehicle.model`, :mod:`vehicle.linear`, :mod:`vehicle.sim`,
:mod:`vehicle.control`, :mod:`vehicle.sysid`.
"""
