r"""MOOS ``.alog`` files: pLogger's layout (:mod:`.layout`), a reader that copes with real pLogger
output (:mod:`.read`: lines cut in :mod:`.records`, kinds in :mod:`.kinds`, time checks in
:mod:`.times`) and the logger's writer (:mod:`.write`).

The layout pLogger writes (MOOS ``Essentials/pLogger/MOOSLogger.cpp``), how the reader
follows MOOS-IvP's ``lib_logutils`` and where it differs, and how values get their kinds are in
``docs/logs.md`` ("The .alog format"). Writing is one ``os.write`` of one whole line per
message, so a logger killed at any moment leaves only whole lines.
"""
