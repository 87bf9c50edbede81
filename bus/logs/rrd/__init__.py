r"""Rerun ``.rrd`` recordings of bus variables: entity paths and timeline (:mod:`.layout`), a
generic writer (:mod:`.write`) and a reader back into a Log (:mod:`.read`).

Layout (knows nothing of vehicles; apps add their own entities through :attr:`RrdWriter.stream`):

- one entity per variable, ``/vars/<NAME>`` (the name escaped as one path part; a name holding
  a backslash or bytes that are not UTF-8 is escaped first, reversibly, see
  :func:`.layout.escape_token`);
- numbers as ``rr.Scalars`` (one scalar per row), strings as ``rr.TextLog``, binary values as a
  ``TextLog`` ``"<binary N bytes>"`` with the bytes in an untyped ``payload`` component (null
  where the payload was lost);
- beside the value, on the same row, untyped components: ``source`` (the posting app,
  ``src:aux`` when aux, escaped like names) and ``seq`` (int64, the message's position in the
  log), so that a log read back from the ``.rrd`` has the same sources and the same order of
  simultaneous messages; ``escaped`` (bool) on the rows of a variable whose text held bytes that
  are not UTF-8 (Rerun drops a whole column it cannot encode), the text then escaped
  (``\xNN``, backslashes doubled);
- one timeline, ``sim_time`` (a duration: seconds since the run's time zero, rounded to ns).
  Rerun's automatic ``log_time``/``log_tick`` timelines are switched off, so a live recording
  and one converted from an ``.alog`` have the same shape. A duration holds ±292 years of ns:
  when a log's times lie beyond ±146 years (a LOGSTART centuries away), the recording's times go
  on the timeline less ``time_offset_s`` (their median, in whole seconds), a time still beyond
  sits at the edge, and every row whose time the timeline does not give back exactly carries it
  in a float64 ``time_s`` component;
- static properties on ``/vars``: ``time_offset_s`` (when not 0) and ``logstart`` (the
  ``.alog``'s LOGSTART).

Live messages are buffered per variable and sent in columns every ``buffer_s`` (0.1 s) of wall
time. Rerun writes a file in batches (flush tick ≈ 0.2 s) and a footer (a chunk manifest) on a
clean close: a writer killed with SIGKILL loses its last ≈ 0.3 s and the footer, but the file
still reads, and ``rerun rrd optimize`` rewrites it whole. A process writing an ``.rrd`` should
close it from a SIGTERM handler (:meth:`RrdWriter.close` is idempotent) and keep the ``.alog``
as the lossless record.
"""
