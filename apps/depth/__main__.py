"""``python -m apps.depth``: run the depth controller."""

from apps.depth.app import DepthApp
from bus.process import main_for

main_for(DepthApp)
