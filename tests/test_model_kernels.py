"""The compiled plant: its disk cache serves a fresh process, a wrapped actuator flies the same
plant as the compiled one, and the kernels' parameter vector is the model's constants."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from vehicle.model import kernels
from vehicle.model.dynamics import build_model
from vehicle.model.files import load_vehicle
from vehicle.model.frames import initial_state
from vehicle.sim.actuator import Tailcone, actual_angles
from vehicle.sim.plant import NonlinearPlant

EXT = load_vehicle("caribou_extended")

_CHILD = """
import json
from vehicle.model import kernels
from vehicle.model.files import load_vehicle
from vehicle.model.frames import initial_state
from vehicle.sim import actuator
from vehicle.sim.plant import NonlinearPlant
p = NonlinearPlant(load_vehicle("caribou_extended"), initial_state(depth=3.0, speed=1.2))
p.step(0.1, 0.5, 0.05, -0.02)
fns = (kernels.advance_held, kernels.rk4, kernels.rhs, actuator._run, actuator._step)
print(json.dumps({f.__name__: [sum(f.stats.cache_hits.values()),
                               sum(f.stats.cache_misses.values())] for f in fns}))
"""


def _child(env_dir) -> dict:
    env = {"NUMBA_CACHE_DIR": str(env_dir), "PATH": "/usr/bin:/bin"}
    out = subprocess.run([sys.executable, "-c", _CHILD], env=env, capture_output=True,
                         text=True, check=True, timeout=600)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_a_fresh_process_loads_the_compiled_plant_from_the_cache(tmp_path):
    # First process on an empty cache: the kernels it calls are compiled (misses) and written;
    # the next process finds every one of them there (hits) and compiles nothing.
    first = _child(tmp_path)
    assert first["advance_held"][1] >= 1 and first["_run"][1] >= 1
    second = _child(tmp_path)
    for name, (_hits, misses) in second.items():
        assert misses == 0, (name, second)
    assert second["advance_held"][0] >= 1 and second["_run"][0] >= 1
    assert list(tmp_path.rglob("*.nbi")), "no cache index written"


class _Wrapped:
    """An actuator wrapping the compiled one through its public interface (as a fault does)."""

    def __init__(self, inner: Tailcone) -> None:
        self.inner = inner

    @property
    def rudder(self) -> float:
        return self.inner.rudder

    @property
    def elevator(self) -> float:
        return self.inner.elevator

    def step(self, rudder_cmd: float, elevator_cmd: float) -> tuple[float, float]:
        return self.inner.step(rudder_cmd, elevator_cmd)


def test_a_wrapped_actuator_flies_the_same_plant_as_the_compiled_one():
    s0 = initial_state(depth=4.0, heading_deg=30.0, speed=1.4)
    plain = NonlinearPlant(EXT, s0, preset="field_faults", position_check=True)
    wrapped = NonlinearPlant(EXT, s0, preset="field_faults", position_check=True)
    wrapped.tailcone = _Wrapped(wrapped.tailcone)
    rng = np.random.default_rng(26)
    for k in range(300):  # 30 s, a new command every second, through position checks
        if k % 10 == 0:
            r, e = rng.uniform(-0.3, 0.3, 2)
        plain.step(0.1, 0.6, r, e)
        wrapped.step(0.1, 0.6, r, e)
        assert np.array_equal(plain.state, wrapped.state)
    assert plain.tailcone.rudder == wrapped.tailcone.rudder
    assert math.isclose(plain.tailcone.rudder_offset, math.radians(-6.0))


def test_run_gives_the_angles_of_step_by_step():
    a, b = Tailcone(EXT.actuator, 0.01), Tailcone(EXT.actuator, 0.01)
    got = a.run(50, 0.2, -0.1)
    want = actual_angles(_Wrapped(b), 50, 0.2, -0.1)
    assert got.shape == (2, 51)
    np.testing.assert_array_equal(got, want)
    assert got[0, 0] == 0.0 and 0.0 < got[0, -1] < 0.2


def test_parameter_vector_holds_the_constants_and_mass_matrix():
    model = build_model(EXT)
    p = model.params
    assert p.shape == (kernels.SIZE,)
    for i, name in enumerate(kernels.CONSTANTS):
        assert p[i] == model.consts[name], name
    n = len(kernels.CONSTANTS)
    np.testing.assert_array_equal(p[n:n + 36].reshape(6, 6), model.M)
    np.testing.assert_array_equal(p[n + 36:].reshape(6, 6), model.Minv)
