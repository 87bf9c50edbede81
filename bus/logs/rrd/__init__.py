"""Rerun ``.rrd`` recordings of bus variables: entity paths and timeline (:mod:`.layout`), a
generic writer (:mod:`.write`) and a reader back into a Log (:mod:`.read`).

Layout (knows nothing of vehicles; apps add their own entities through :attr:`RrdWriter.stream`):

- one entity per variable, ``/vars/<NAME>`` (the name escaped as one path part);
- numbers as ``rr.Scalars`` (one scalar per row), strings as ``rr.TextLog``, binary values as a
  ``TextLog`` ``"<binary N bytes>"`` (the payload stays in the ``.alog``/``.blog``);
- beside the value, on the same row, two untyped components: ``source`` (the posting app,
  ``src:aux`` when aux) and ``seq`` (int64, the message's position in the log), so that a log
  read back from the ``.rrd`` has the same sources and the same order of simultaneous messages;
- one timeline, ``sim_time`` (a duration: seconds since the run's time zero, rounded to ns).
  Rerun's automatic ``log_time``/``log_tick`` timelines are switched off, so a live recording
  and one converted from an ``.alog`` have the same shape.

Live messages are buffered per variable and sent in columns every ``buffer_s`` (0.1 s) of wall
time. Rerun writes a file in batches (flush tick ≈ 0.2 s) and a footer (a chunk manifest) on a
clean close: a writer killed with SIGKILL loses its last ≈ 0.3 s and the footer, but the file
still reads, and ``rerun rrd optimize`` rewrites it whole. A process writing an ``.rrd`` should
close it from a SIGTERM handler (:meth:`RrdWriter.close` is idempotent) and keep the ``.alog``
as the lossless record.
"""
