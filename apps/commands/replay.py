"""``auv replay LOG [--web] [--save OUT.rrd]``: look at a run in the Rerun viewer.

An ``.rrd`` opens in the native viewer; an ``.alog`` is first converted to a temporary ``.rrd``
(:mod:`apps.logger.recording`). ``--web`` serves the web viewer on 127.0.0.1 only, the
recording as a file over HTTP (:class:`FileServer`); ``--save`` converts, reads back and
compares, exit status 1 when Rerun dropped or changed anything. The viewer is the ``rerun``
binary (:func:`bus.logs.rrd.layout.rerun_binary`) in its own process group. Each mode in full:
docs/logs.md ("auv replay").
"""

from __future__ import annotations

import argparse
import contextlib
import shutil
import signal
import subprocess
import sys
import tempfile
import urllib.parse
from collections.abc import Iterator
from pathlib import Path

from apps.commands.viewer import (
    HOST,
    page_url,
    rerun_cmd,
    stop_process,
    wait_listening,
)
from apps.errors import UsageError
from bus.argtypes import PORT_OR_ANY, number
from bus.netconf import free_port

NAME = "replay"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``LOG``, ``--web``, ``--save`` and the port options."""
    p.add_argument("log", metavar="LOG", help=".alog or .rrd file")
    p.add_argument("--web", action="store_true", help=f"serve the web viewer on {HOST}")
    p.add_argument("--save", metavar="OUT.rrd", help="write the .rrd and open nothing")
    p.add_argument("--web-port", type=PORT_OR_ANY,
                   default=0, help="web viewer port (default: a free one)")
    p.add_argument("--data-port", type=PORT_OR_ANY, default=0,
                   help="port serving the recording to the web viewer (default: a free one)")
    p.add_argument("--startup-timeout", type=number(0, 3600, above=True, units='s'), default=30.0,
                   help="seconds to wait for the web viewer to listen")


def viewer_command(rrd: str | Path, *, web: bool = False, web_port: int = 0) -> list[str]:
    """The ``rerun`` command line that shows ``rrd`` (a path; with ``web``, the recording's
    HTTP URL: the viewer then only hosts its page, on 127.0.0.1)."""
    web_args = ("--serve-web", "--bind", HOST, "--web-viewer-port", str(web_port)) if web else ()
    return rerun_cmd(*web_args, str(rrd))


class FileServer:
    """Serves one file over HTTP on 127.0.0.1 (GET and HEAD of ``/<name>``; anything else 404),
    with ``Access-Control-Allow-Origin: *`` so that the web viewer's page, on another port,
    may fetch it. A thread of this process; :meth:`close` stops it."""

    def __init__(self, path: Path, port: int = 0) -> None:
        import http.server
        import threading

        self.path = Path(path)
        name = "/" + urllib.parse.quote(self.path.name)
        size = self.path.stat().st_size
        file = self.path

        class Handler(http.server.BaseHTTPRequestHandler):
            def _head(self) -> bool:
                if self.path.split("?", 1)[0] != name:
                    self.send_error(404)
                    return False
                self.send_response(200)
                self.send_header("Content-Type", "application/octet-stream")
                self.send_header("Content-Length", str(size))
                self.send_header("Access-Control-Allow-Origin", "*")
                self.send_header("Cache-Control", "no-store")
                self.end_headers()
                return True

            def do_HEAD(self) -> None:  # noqa: N802 - http.server's names
                self._head()

            def do_GET(self) -> None:  # noqa: N802
                if self._head():
                    with open(file, "rb") as f, contextlib.suppress(ConnectionError):
                        shutil.copyfileobj(f, self.wfile, 1 << 20)

            def log_message(self, *args: object) -> None:  # quiet: stdout carries the URL
                pass

        self.server = http.server.ThreadingHTTPServer((HOST, port), Handler)
        self.server.daemon_threads = True
        self.url = f"http://{HOST}:{self.server.server_address[1]}{name}"
        self._thread = threading.Thread(target=self.server.serve_forever, daemon=True)
        self._thread.start()

    def close(self) -> None:
        """Stop serving and free the port."""
        self.server.shutdown()
        self.server.server_close()


@contextlib.contextmanager
def _as_rrd(path: Path) -> Iterator[Path]:
    """The log as an ``.rrd`` path: itself, or a temporary conversion removed afterwards."""
    from bus.logs import sniff_format

    if _sniff(path, sniff_format) == "rrd":
        yield path
        return
    with tempfile.TemporaryDirectory(prefix="auv-replay-") as tmp:
        out = Path(tmp) / (path.stem + ".rrd")
        for problem in _convert(path, out):
            print(f"auv replay: {problem}", file=sys.stderr)
        yield out


def _sniff(path: Path, sniff) -> str:
    from bus.logs.types import LogError

    try:
        return sniff(path)
    except LogError as exc:
        raise UsageError(str(exc)) from None


def _convert(src: Path, out: Path, log=None) -> list[str]:
    """Convert ``src`` (already loaded as ``log``, if given) to ``out``; returns what Rerun
    warned about while writing (a warning means data left out)."""
    import warnings

    from rerun.error_utils import RerunWarning

    from apps.commands.log import open_log
    from apps.logger import recording

    log = open_log(src) if log is None else log
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", RerunWarning)
        recording.convert(log, out, run_id=src.stem)
    return [f"rerun: {w.message}" for w in caught if issubclass(w.category, RerunWarning)]


def _save(src: Path, out: Path) -> int:
    """``--save``: convert, read the copy back, print what it lacks; 0 when nothing."""
    from apps.commands.log import open_log
    from bus.logs.compare import differences
    from bus.logs.rrd.read import read_rrd
    from bus.logs.types import LogError

    log = open_log(src)
    problems = _convert(src, out, log)
    try:
        back = read_rrd(out)
    except LogError as exc:
        problems.append(str(exc))
    else:
        problems += differences(log, back)
    if log.warnings:
        print(f"auv replay: {len(log.warnings)} warnings reading {src} "
              "(`auv log info` lists them)", file=sys.stderr)
    if problems:
        print(f"auv replay: {out} does not hold everything in {src}:", file=sys.stderr)
        for line in problems:
            print(f"  {line}", file=sys.stderr)
        return 1
    print(f"wrote {out} ({len(log.series)} variables, {log.lines} samples, checked)",
          file=sys.stderr)
    return 0


class _Stopped(Exception):
    pass


def _on_signal(signum: int, frame: object) -> None:
    raise _Stopped


def _show(rrd: Path, args: argparse.Namespace) -> int:
    web_port = args.web_port or free_port()
    files = FileServer(rrd, args.data_port) if args.web else None
    cmd = viewer_command(files.url if files else rrd, web=args.web, web_port=web_port)
    proc = None
    try:
        # The viewer's own chatter goes to our stderr: stdout carries only the URL.
        proc = subprocess.Popen(cmd, stdout=2, start_new_session=True)
        if args.web:
            if not wait_listening(web_port, proc, args.startup_timeout):
                print(f"auv replay: the web viewer did not start (status {proc.poll()})",
                      file=sys.stderr)
                return 1
            print(page_url(web_port, files.url), flush=True)
        rc = proc.wait()
        if rc != 0:
            hint = "" if args.web else " (no display? try --web or --save)"
            print(f"auv replay: the Rerun viewer exited with status {rc}{hint}", file=sys.stderr)
            return 1
        return 0
    finally:
        if proc is not None:
            stop_process(proc)
        if files is not None:
            files.close()


def run(args: argparse.Namespace) -> int:
    """Convert, save, or show a log; SIGTERM or Ctrl-C stop it cleanly (status 0)."""
    old = {s: signal.signal(s, _on_signal) for s in (signal.SIGTERM, signal.SIGINT)}
    try:
        return _run(args)
    except _Stopped:
        return 0
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _run(args: argparse.Namespace) -> int:
    path = Path(args.log)
    if args.save and args.web:
        raise UsageError("--save writes a file and opens nothing; leave out --web")
    if args.save:
        out = Path(args.save)
        if out.exists() and out.resolve() == path.resolve():
            raise UsageError(f"--save {out}: that is the input file")
        from bus.logs import sniff_format

        if _sniff(path, sniff_format) == "rrd":
            shutil.copyfile(path, out)
            print(f"wrote {out}", file=sys.stderr)
            return 0
        return _save(path, out)
    with _as_rrd(path) as rrd:
        return _show(rrd, args)
