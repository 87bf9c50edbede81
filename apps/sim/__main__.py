"""``python -m apps.sim``: run the simulator app."""

from apps.sim.app import SimApp
from bus.process import main_for

main_for(SimApp)
