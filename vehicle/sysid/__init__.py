"""System identification of the linear plane models from recorded step missions (§9.3).

Pure numerical code, no bus: the command line (:mod:`apps.commands.sysid`) loads the logs and
hands plain arrays (:class:`vehicle.sysid.signals.Signal`) to these modules.

- :mod:`~vehicle.sysid.signals`: bus ↔ model sign mapping of arrays, resampling.
- :mod:`~vehicle.sysid.differentiate`: rates differentiated from the logged angles (zero
  phase) for logs without a rate variable.
- :mod:`~vehicle.sysid.steps`: where the steps are: the helm's ``SYSID_STEP`` markers, the
  control flags, the command sources, or the deflection signals alone.
- :mod:`~vehicle.sysid.extent`: how far past a step the record stays in the linear range
  (speed, fin saturation, surface, roll).
- :mod:`~vehicle.sysid.windows`: the windows of the steps (or given by hand), screens against
  disturbances in the other plane.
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
- :mod:`~vehicle.sysid.options`: the options, the defaults chosen from the data, the free list,
  the pitch seed.
- :mod:`~vehicle.sysid.collect`: the windows of every log and their data (identify's stage 1).
- :mod:`~vehicle.sysid.identify`: the whole procedure for one plane (:func:`identify`).
- :mod:`~vehicle.sysid.verdict`: whether the fit can be trusted (exit status 3 when not).
- :mod:`~vehicle.sysid.analytic`: the analytic linearisation's RMS on the same windows.
- :mod:`~vehicle.sysid.report`: tables and the JSON document.
- :mod:`~vehicle.sysid.figures`: PNGs (matplotlib, optional) and a Rerun recording.
- :mod:`~vehicle.sysid.speeds`: carrying a fitted set to other speeds (T9.3's rule).
- :mod:`~vehicle.sysid.synth`: synthetic step missions (tests, benchmark).

May import: :mod:`vehicle.model`, :mod:`vehicle.linear`, :mod:`vehicle.sim`,
:mod:`vehicle.control`.
"""
