"""``python -m apps.pitch``: run the pitch controller."""

from apps.pitch.app import PitchApp
from bus.process import main_for

main_for(PitchApp)
