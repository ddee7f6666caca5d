"""GUI layer: commands, task panels, view providers (the only FreeCADGui/Qt importers)."""
import os

ICON_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
    os.path.dirname(os.path.abspath(__file__))))), "resources", "icons")


def icon(name):
    """Path of an icon in resources/icons."""
    return os.path.join(ICON_DIR, name + ".svg")
