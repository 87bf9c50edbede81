"""A community in one process: the members of :mod:`bus.member` without a network.

:mod:`bus.local.lockstep` is the clock (:class:`LocalLockstep`), :mod:`bus.local.member` an
app's membership (:class:`LocalMember`), :mod:`bus.local.recorder` the member that keeps
what a run posted in memory (:class:`LocalRecorder`). Nothing here imports Zenoh.
"""

from bus.local.lockstep import LocalLockstep
from bus.local.member import LocalMember
from bus.local.recorder import LocalRecorder

__all__ = ["LocalLockstep", "LocalMember", "LocalRecorder"]
