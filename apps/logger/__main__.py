"""``python -m apps.logger``: run the logger."""

from apps.logger.app import LoggerApp
from bus.process import main_for

main_for(LoggerApp)
