"""``python -m apps.helm``: run the helm."""

from apps.helm.app import HelmApp
from bus.process import main_for

main_for(HelmApp)
