"""``python -m apps.speed``: run the speed controller."""

from apps.speed.app import SpeedApp
from bus.process import main_for

main_for(SpeedApp)
