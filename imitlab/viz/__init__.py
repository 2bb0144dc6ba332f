"""Visualisation: meshcat views, plots and widget callbacks.

meshcat, ipywidgets and matplotlib are imported only under ``imitlab.viz``.
"""

from .server import MeshcatServer, close_all
from .viewer import RobotViewer

__all__ = ["RobotViewer", "MeshcatServer", "close_all"]
