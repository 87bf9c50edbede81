r"""Rerun ``.rrd`` recordings of bus variables: entity paths and timeline (:mod:`.layout`), a
generic writer (:mod:`.write`) and a reader back into a Log (:mod:`.read`).

One entity per variable (``/vars/<NAME>``), numbers as ``rr.Scalars``, strings as ``rr.TextLog``,
with the source and sequence beside each value, on one ``sim_time`` timeline (s since the run's
time zero); apps add their own entities through :attr:`RrdWriter.stream`. The layout in full,
and what a writer killed mid-run loses: docs/logs.md ("The .rrd layout").
"""
