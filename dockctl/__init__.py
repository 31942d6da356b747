"""dockctl: batch scenario runner for HOME-I AUV planar docking."""

__version__ = "0.1.0"
