"""The MOOS baseline of ``auv bench bus``: a C++ libMOOS client → MOOSDB → C++ client ping-pong.

Two :file:`moos_pingpong.cpp` clients (beside this module) exchange doubles through a real MOOSDB
as the Python bench's two processes do through Zenoh: each value is the sender's
``CLOCK_MONOTONIC`` in ns, each receiver takes the one-way time in its mail callback and answers
from there. The client is compiled once (with ``g++``) against the libMOOS that
``../shared/tools/build-moosdb`` builds, and cached beside its binaries under a name holding the
source's hash. Where that build is not available the bench says so instead of a figure.

:func:`find_moosdb` (also ``auv bench moos``'s) takes the MOOSDB from ``--moos-bin DIR``, else
``MOOSDB`` on the PATH, else the ``build-moosdb`` script of ``../shared/tools`` beside this
clone (built once, then cached).
"""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import threading
from pathlib import Path

from bus.children import terminate
from bus.netconf import free_port

ROOT = Path(__file__).resolve().parents[2]
SOURCE = Path(__file__).with_name("moos_pingpong.cpp")
_LIBMOOS_DIRS = ("Utils", "Thirdparty/PocoBits", "Thirdparty/AppCasting", "Thirdparty/getpot",
                 "Comms", "DB", "App")


BUILD_SCRIPT = ROOT / ".." / "shared" / "tools" / "build-moosdb"


def find_moosdb(moos_bin: str | None = None, progress=print) -> Path:
    """The MOOSDB executable (see the module docstring); RuntimeError if there is none."""
    if moos_bin:
        p = Path(moos_bin) / "MOOSDB"
        if not p.is_file():
            raise RuntimeError(f"--moos-bin {moos_bin}: no MOOSDB there (expected {p})")
        return p
    on_path = shutil.which("MOOSDB")
    if on_path:
        return Path(on_path)
    if BUILD_SCRIPT.exists():
        progress(f"MOOSDB from {BUILD_SCRIPT.resolve()} (built once, then cached)")
        r = subprocess.run([str(BUILD_SCRIPT)], capture_output=True, text=True)
        if r.returncode == 0 and r.stdout.strip():
            return Path(r.stdout.strip().splitlines()[-1]) / "MOOSDB"
        raise RuntimeError(f"build-moosdb failed: {r.stderr.strip()[-500:]}")
    raise RuntimeError("no MOOSDB: give --moos-bin DIR, put MOOSDB on the PATH, or keep "
                       "../shared/tools/build-moosdb beside this clone")


def build_pingpong(moosdb: Path) -> Path:
    """Compile :data:`SOURCE` against the libMOOS of ``moosdb``'s build (cached); the binary.

    Raises
    ------
    RuntimeError
        If the build folder holds no libMOOS sources and library (a MOOSDB not built by
        ``build-moosdb``), or the compiler fails (its message, shortened).
    """
    bin_dir = moosdb.parent
    cache = bin_dir.parent.parent  # <cache>/build/bin/MOOSDB
    src = cache / "core-moos" / "Core" / "libMOOS"
    lib = cache / "build" / "lib" / "libMOOS.a"
    if not (src.is_dir() and lib.is_file()):
        raise RuntimeError(f"no libMOOS sources and library beside {moosdb} (build it with "
                           "../shared/tools/build-moosdb)")
    digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:12]
    exe = bin_dir / f"auv-moos-pingpong-{digest}"
    if exe.is_file():
        return exe
    if shutil.which("g++") is None:
        raise RuntimeError("no g++ to compile the MOOS baseline's client (apt-get install g++)")
    inc = [f"-I{src / d / 'include'}" for d in _LIBMOOS_DIRS]
    inc += [f"-I{src / 'include'}", f"-I{cache / 'build' / 'Core' / 'libMOOS' / 'include'}"]
    tmp = exe.with_suffix(".tmp")
    r = subprocess.run(["g++", "-O2", "-std=c++14", *inc, str(SOURCE), str(lib), "-lpthread",
                        "-o", str(tmp)], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"compiling {SOURCE.name} failed: {r.stderr.strip()[-400:]}")
    tmp.replace(exe)
    return exe


def measure_moos(moosdb: Path, exchanges: int, warm_up: int = 200) -> list[float]:
    """One-way times (µs) of ``exchanges`` ping-pongs (two samples each) through a fresh MOOSDB.

    The first ``warm_up`` exchanges are not kept.

    Raises
    ------
    RuntimeError
        If a client does not connect or does not finish in time.
    """
    exe = build_pingpong(moosdb)
    port, n = free_port(), warm_up + exchanges
    procs: list[subprocess.Popen] = []
    try:
        procs.append(subprocess.Popen(
            [str(moosdb), f"--moos_port={port}", "--moos_community=benchbus",
             "--moos_suicide_disable", f"--audit_port={free_port()}", "--moos_no_colour"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        out: dict[str, list[float]] = {}
        connected = {"echo": threading.Event(), "ping": threading.Event()}
        readers = []

        def read(role: str, p: subprocess.Popen) -> None:
            for line in p.stdout:  # libMOOS may print a line of its own before ours
                if line.startswith("CONNECTED"):
                    connected[role].set()
                elif line.startswith("SAMPLES_US"):
                    out[role] = [float(x) for x in line.split()[1:]]

        for role in ("echo", "ping"):  # the echo registers before the first ping leaves
            p = subprocess.Popen([str(exe), "--port", str(port), "--role", role, "--count",
                                  str(n)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                                 text=True)
            procs.append(p)
            readers.append(threading.Thread(target=read, args=(role, p), daemon=True))
            readers[-1].start()
            if not connected[role].wait(15):
                raise RuntimeError(f"the MOOS {role} client did not connect to the MOOSDB")
        for t in readers:
            t.join(150)
        if len(out.get("echo", ())) < n or len(out.get("ping", ())) < n:
            got = {k: len(v) for k, v in out.items()}
            raise RuntimeError(f"MOOS ping-pong did not finish: {got} of {n} each")
        return out["echo"][warm_up:] + out["ping"][warm_up:]
    finally:
        for p in reversed(procs):
            terminate(p)
