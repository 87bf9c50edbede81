"""``auv batch``: Monte Carlo batches of in-process missions on Dask.

- :mod:`~apps.batch.vary`: the ``--vary KEY=DIST`` grammar (what may vary, how it is drawn);
- :mod:`~apps.batch.plan`: the batch's flights (seeds, draws, levels of listed values);
- :mod:`~apps.batch.flight`: one flight, in a worker: the perturbed vehicle copy, the mission
  flown in-process (:func:`apps.launch.inproc.launch_inproc`), the row of its figures;
- :mod:`~apps.batch.figures`: a flight's figures (per-leg errors, settling, overshoot,
  all-stops) from the variables recorded in memory;
- :mod:`~apps.batch.table`: the table of every flight (Parquet or CSV) and what a restart reuses;
- :mod:`~apps.batch.report`: percentiles and the PNG of the distributions;
- :mod:`~apps.batch.cluster`: the flights on ``dask.distributed`` (a local cluster of worker
  processes, or a running scheduler) with a progress bar.
"""
