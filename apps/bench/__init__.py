"""The benchmarks of ``auv bench …``: commands that print figures, one module per benchmark.

- :mod:`~apps.bench.command`: the ``auv bench`` command (its options, the dispatch, printing).
- :mod:`~apps.bench.bus`: ``auv bench bus``, latency, throughput and burst loss between two
  processes on loopback.
- :mod:`~apps.bench.sim`: ``auv bench sim``, the nonlinear simulator's real-time factor.
- :mod:`~apps.bench.mission`: ``auv bench mission [--inproc]``, a mission's real-time factor
  with every app a process, and the in-process runner's beside it.
- :mod:`~apps.bench.moos`: ``auv bench moos``, the MOOS bridge beside the MOOS baseline.
- :mod:`~apps.bench.logs`: ``auv bench logs``, reading and converting ``.alog`` / ``.rrd``.
- :mod:`~apps.bench.view`: ``auv bench view``, a mission's wall time with and without a viewer.
- :mod:`~apps.bench.batch`: ``auv bench batch``, the batch runner's throughput.
- :mod:`~apps.bench.soak`: ``auv bench soak``, hours of lockstep mission: lost posts, memory.
- :mod:`~apps.bench.sysid`: ``auv sysid --bench``, the timing of a four-window yaw fit.

Speed and memory figures are measured here, never in timed tests.
"""
