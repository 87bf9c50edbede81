r"""MOOS ``.alog`` files: pLogger's layout (:mod:`.layout`), a reader that copes with real pLogger
output (:mod:`.read`: lines cut in :mod:`.records`, kinds in :mod:`.kinds`, time checks in
:mod:`.times`) and the logger's writer (:mod:`.write`).

The layout, as pLogger writes it (MOOS ``Essentials/pLogger/MOOSLogger.cpp``, ``DoBanner`` and
``DoAsyncLog``) and as the real log in ``shared/data/alog/`` shows it::

    %%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%     (59 '%')
    %% LOG FILE:       ./LOG_X/LOG_X.alog
    %% FILE OPENED ON  Wed Aug  4 15:07:56 2021                    (C ctime, local time)
    %% LOGSTART               1628104076.48                         (%20.12g, right-aligned)
    %%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%%
    0.659           LOGGER_DIRECTORY     pLogger         ./LOG_X␠
    0.868           PNODEREPORTER_PID    pNodeReporter   1634.00000␠␠␠
    0.868           NODE_REPORT_LOCAL_FIRST pNodeReporter   NAME=pearl,TYPE=ship,…␠

Each field is written left-aligned to its width *and then one space*, and a field longer than
its width is written whole (C++ ``setw`` never truncates), so long names push the rest of the
line right by their excess (``NODE_REPORT_LOCAL_FIRST`` above):

- time since LOGSTART: fixed, 3 decimals, width 15, then ``' '``;
- variable name: width 20, then ``' '``;
- source: width 15 (``src:aux`` when aux logging is on), then ``' '``;
- value: a double is fixed with 5 decimals, left-aligned in width 12 (``1634.00000␠␠``); a
  string is written as is; then a final ``' '`` (every pLogger line ends with a space).

Binary values go, as in pLogger, to a ``.blog`` beside the ``.alog``: the line's time, name and
source fields, then the raw bytes, then a newline; the ``.alog`` line holds the reference
``<MOOS_BINARY>File=NAME.blog,Offset=N,Bytes=M</MOOS_BINARY>`` (offset of the first payload
byte). With ``mark_datatype`` a ``%% DATATYPE MARKING ON`` header line is written and values get
pLogger's ``D:``/``S:`` prefixes.

Reading follows MOOS-IvP's own reader (``lib_logutils/LogUtils.cpp``, ``getNextRawALogEntry``,
and ``aloggrep``'s "bad lines"), and says where it differs:

- A physical line ends at ``\n``. In a CRLF file (most lines end in ``\r\n``) one ``\r``
  before it is dropped; elsewhere a ``\r`` is data (an NMEA ``AIS_REPORT`` posted with its
  ``\r\n`` keeps it).
- An **entry line** has, from its first character, a time, a variable name and a source, each
  ended by spaces or tabs; the value is the rest of the line. MOOS-IvP wants the time's first
  character to be a digit; here the time is any number (``-16.053``, ``1.2e3``: a sign, a
  point, an exponent) so that times before LOGSTART are kept, and an empty value is an entry too
  (pLogger writes an empty string post as ``TIME NAME SRC`` and spaces, e.g. the shared log's
  ``IVPHELM_MODESET``; MOOS-IvP skips such lines). ``nan``/``inf`` are not times.
- Lines starting with ``%%`` are header or comment lines wherever they are, and a line starting
  with ``%`` before the first entry. Header fields of every pLogger generation are read:
  ``%% LOG FILE:`` (``%% LOGFILE``), ``%% FILE OPENED ON``, ``%% LOGSTART``, ``%% DATATYPE
  MARKING ON``. A second header with another LOGSTART (logs joined with ``cat``) is warned
  about; the times after it are kept as written.
- Every other line after an entry -- one that starts with a blank or a tab, whose first field is
  not a number, or that has fewer than three fields -- is a **continuation line**: pLogger
  writes a string with newlines verbatim (MOOSDB's ``DB_VARSUMMARY`` is a table of one row a
  variable, each ending in ``"\n"``, so its entry is followed by one line a variable and a
  line holding pLogger's final space), and MOOS-IvP skips these lines. Here they are
  **joined** to the value of the entry above them with ``"\n"`` (pLogger's final space then
  ends the last of them), so the value is the one posted; ``Log.continuation_lines`` and a
  ``continuation`` warning per variable count them. A continuation line is never counted as an
  entry. A line of a multi-line value that itself looks like an entry (``1 alpha OK``: a
  number, then two words) MOOS-IvP counts as one; in a file in pLogger's columns (its times
  padded to 15 columns and a space) such a line whose time field is not padded so, right after a
  string entry or its continuation lines, is a continuation line too (``entry_like`` warning);
  elsewhere (tabs, other writers) it cannot be told from an entry. Lines after a number or a binary
  reference, or before the first entry, belong to no value (``stray_line`` warning); empty
  lines at the end of the file are ignored, and a last line cut before its newline that is no
  entry is ignored (``cut_line``).
- The value starts where the source field's padding ends, so a string keeps leading spaces of
  its own; with tabs (or fewer blanks than the padding) it starts at the first non-blank, as in
  MOOS-IvP. The final separator space pLogger writes is removed.
- Kinds (:mod:`bus.logs.alog.kinds`): a value is a double when it has pLogger's double layout
  (a number -- fixed-point, or with an exponent as pLogger wrote before ``ios::fixed``, or
  ``nan``/``inf`` -- left-aligned in a field of 12, see :func:`is_double_text`) in a file
  whose writer pads doubles (a number of 12 characters or more has no padding, from pLogger
  either, and is a double only there). An unmarked ``.alog`` records no types, and app strings
  that look like numbers (``040821``, ``9001``) are not padded, so they stay strings (a string
  written padded exactly like a double would read back as a double; MOOS-IvP instead calls
  every number-looking value a double). With ``%% DATATYPE MARKING ON``, ``D:``/``S:``
  decide. A variable is of the kind of a strict majority of its values (a tie: string); a
  garbage or cut value in a double variable is dropped and named (file:line) in a
  ``bad_value`` warning, and the variable stays numeric.
- Times (:mod:`bus.logs.alog.times`): entries are sorted stably by time (``alogsort``); entries
  out of time order, before LOGSTART, far outside the log's bulk of times, or with an unusable
  time (dropped) are counted, each kind in one warning with its first line.
- NUL bytes are kept as characters; a file whose first 64 KiB are more than 10 % control bytes
  is refused as binary, naming the line.

Strings keep their exact text (leading spaces, commas, ``=`` ...) and lose only the final
separator space.

Writing is one ``os.write`` of one whole line per message on an unbuffered file descriptor, so a
logger killed at any moment leaves only whole lines, and nothing it wrote before is lost. Newlines
inside a string value are written as spaces (a line is a message).
"""
