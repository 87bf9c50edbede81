"""MOOS ``.alog`` files: pLogger's layout (:mod:`.layout`), a reader that copes with real pLogger
output (:mod:`.read`) and the logger's writer (:mod:`.write`).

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

Reading: ``%%`` lines anywhere are header/comment lines; data lines are sorted stably by time;
a variable is a double when every one of its values has pLogger's double layout (a fixed-point
number left-aligned in 12 columns, see :func:`is_double_text`); an unmarked ``.alog`` records no
types, and app strings that look like numbers (``040821``, ``9001``) are not padded, so they stay
strings (a string written padded exactly like a double would read back as a double). Strings
keep their exact text (leading spaces, commas, ``=`` …): the value starts where the source
field's padding ends and loses only the final separator space.

Writing is one ``os.write`` of one whole line per message on an unbuffered file descriptor, so a
logger killed at any moment leaves only whole lines, and nothing it wrote before is lost. Newlines
inside a string value are written as spaces (a line is a message).
"""
