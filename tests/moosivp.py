"""The real MOOS-IvP apps for the tests marked ``moosivp``: pHelmIvP, pNodeReporter,
pMarinePIDV22, pLogger, alogscan ... built from ``../shared/vendor`` by
``../shared/tools/build-moos-ivp`` (a session fixture, cached after the first build, like
:mod:`moosdb`). Where ``../shared`` is missing the tests skip with that reason; where it exists,
a failed build fails them. MOOS apps are started by name on ``PATH`` (MOOS names an app after
its argv[0]), with the test's .moos file (its port, community and warp)."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest
from moosdb import SHARED, MoosDB, built

from bus.children import terminate

BUILD = SHARED / "tools" / "build-moos-ivp"
DOCS = Path(__file__).parents[1] / "docs" / "moos"


@pytest.fixture(scope="session")
def moosivp_bin() -> Path:
    """The folder of the MOOS-IvP binaries (built on first use: 6-10 minutes on 2 cores)."""
    return built(BUILD, "pHelmIvP and the others", timeout=2400)


class MoosIvp:
    """A MOOSDB and MOOS-IvP apps run from one .moos file in a test's folder."""

    def __init__(self, bin_dir: Path, tmp: Path, warp: float, extra: str = "",
                 bhv: str | None = None) -> None:
        self.bin, self.tmp, self.warp = bin_dir, tmp, warp
        self.db = MoosDB(bin_dir, tmp, warp=warp)
        text = (DOCS / "caribou.moos").read_text()
        text = re.sub(r"(?m)^ServerPort\s*=.*$", f"ServerPort = {self.db.port}", text)
        text = re.sub(r"(?m)^Community\s*=.*$", f"Community  = {self.db.community}", text)
        text = re.sub(r"(?m)^MOOSTimeWarp\s*=.*$", f"MOOSTimeWarp = {warp:g}", text)
        self.moos = tmp / "caribou.moos"
        self.moos.write_text(text + extra)
        (tmp / "caribou.bhv").write_text(bhv or (DOCS / "caribou.bhv").read_text())
        self.procs: list[subprocess.Popen] = []

    def start(self, *apps: str | tuple[str, str]) -> MoosIvp:
        """Start the MOOSDB, then each app by name, or (name, alias) for a second instance
        under its own ProcessConfig (output in ``<alias>.out``)."""
        self.db.start()
        env = {**os.environ, "PATH": f"{self.bin}:{os.environ.get('PATH', '')}"}
        for app in apps:
            name, alias = app if isinstance(app, tuple) else (app, app)
            argv = [name, self.moos.name] + ([f"--alias={alias}"] if alias != name else [])
            with open(self.tmp / f"{alias}.out", "w") as out:
                self.procs.append(subprocess.Popen(argv, cwd=self.tmp, stdout=out,
                                                   stderr=subprocess.STDOUT, env=env))
        return self

    def stop(self) -> None:
        """SIGTERM the apps (pLogger closes its log), then the MOOSDB."""
        for p in self.procs:
            terminate(p)
        self.db.stop()

    def tool(self, *argv: str) -> str:
        """Run a MOOS-IvP tool (alogscan ...) to its end; its standard output."""
        r = subprocess.run([str(self.bin / argv[0]), *argv[1:]], capture_output=True,
                           text=True, timeout=120, cwd=self.tmp)
        assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
        return r.stdout
