"""``python -m apps.moosbridge``: run the MOOS bridge (``auv bridge moos`` is the short form)."""

from apps.moosbridge.app import MoosBridgeApp
from bus.process import main_for

main_for(MoosBridgeApp)
