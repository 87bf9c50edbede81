"""System identification of the linear plane models from recorded step missions (§9.3, issue 6).

Pure numerical code, no bus: the command line (:mod:`apps.commands.sysid`) loads the logs and
hands plain arrays (:class:`vehicle.sysid.signals.Signal`) to these modules.

- :mod:`~vehicle.sysid.signals`: bus ↔ model sign mapping of arrays, resampling.
- :mod:`~vehicle.sysid.windows`: step windows from the helm's ``SYSID_STEP`` markers (or the
  control flags / command sources), screens against disturbances in the other plane.
- :mod:`~vehicle.sysid.model`: batched plane matrices, first-order-hold discretisation and
  simulation of many parameter sets and windows at once.
- :mod:`~vehicle.sysid.accel`: initial angular acceleration per deflection (T9.1/T9.2) and the
  inertia it implies.
- :mod:`~vehicle.sysid.data`: the fit's inputs per window (grid, measured rate, modelled duct
  angle, initial state).
- :mod:`~vehicle.sysid.problem`: the residuals (plane model, input offset and latency,
  initial states) for batches of unknown vectors.
- :mod:`~vehicle.sysid.fit`: the fit itself (least squares with a Jacobian, or Nelder–Mead).
- :mod:`~vehicle.sysid.trust`: standard errors, sensitivity singular values, structurally
  undeterminable directions, ±10 % sensitivity (T9.6).
- :mod:`~vehicle.sysid.options`: the options, the free list, the pitch seed.
- :mod:`~vehicle.sysid.identify`: the whole procedure for one plane (:func:`identify`).
- :mod:`~vehicle.sysid.analytic`: the analytic linearisation's RMS on the same windows.
- :mod:`~vehicle.sysid.report`: tables and the JSON document.
- :mod:`~vehicle.sysid.figures`: PNGs (matplotlib, optional) and a Rerun recording.
- :mod:`~vehicle.sysid.speeds`: carrying a fitted set to other speeds (T9.3's rule).
- :mod:`~vehicle.sysid.synth`: synthetic step missions (tests, benchmark).
- :mod:`~vehicle.sysid.bench`: timing of a four-window fit.

May import: :mod:`vehicle.model`, :mod:`vehicle.linear`, :mod:`vehicle.sim`,
:mod:`vehicle.control`.
"""
