"""``python -m apps.heading``: run the heading controller."""

from apps.heading.app import HeadingApp
from bus.process import main_for

main_for(HeadingApp)
