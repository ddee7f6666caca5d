# PolarFill add-on: GUI initialisation, registers the PolarFill workbench.
#
# FreeCAD 0.20 runs this file with exec() inside a function: there is no
# __file__, and names defined at the top level here are NOT visible inside the
# class body or its methods.  So everything the class needs is imported inside
# it.  The add-on folder is on sys.path; the icon is found through
# ``freecad_polarfill.__file__``.  Commands live in
# ``freecad_polarfill.freecad.gui.commands`` (a list ``COMMANDS`` of registered
# command names); while that module does not exist the workbench loads with
# no commands.
import FreeCADGui


class PolarFillWorkbench(FreeCADGui.Workbench):
    """Fill n-sided holes with G2 polar caps or rational Coons patches."""

    import os as _os
    import freecad_polarfill as _pkg
    MenuText = "PolarFill"
    ToolTip = "Fill n-sided holes with G2 polar caps or rational Coons patches"
    Icon = _os.path.join(_os.path.dirname(_os.path.dirname(_os.path.abspath(_pkg.__file__))),
                         "resources", "icons", "PolarFill.svg")
    del _os, _pkg

    def Initialize(self):
        """Load the GUI commands (if present) into a toolbar and a menu."""
        import importlib
        import importlib.util
        import FreeCAD
        name = "freecad_polarfill.freecad.gui.commands"
        try:
            spec = importlib.util.find_spec(name)
        except ImportError:
            spec = None
        if spec is None:
            FreeCAD.Console.PrintLog(f"PolarFill: {name} not found; no commands yet\n")
            self.commands = []
            return
        try:
            module = importlib.import_module(name)
        except Exception as exc:  # never break FreeCAD's start-up
            FreeCAD.Console.PrintError(f"PolarFill: cannot load {name}: {exc}\n")
            self.commands = []
            return
        self.commands = list(getattr(module, "COMMANDS", []))
        if self.commands:
            self.appendToolbar("PolarFill", self.commands)
            self.appendMenu("PolarFill", self.commands)

    def Activated(self):
        pass

    def Deactivated(self):
        pass

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(PolarFillWorkbench())
