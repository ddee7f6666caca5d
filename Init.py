# PolarFill add-on: application (non-GUI) initialisation.
#
# FreeCAD executes this file with exec() at start-up (no __file__); the add-on
# folder is on sys.path, so ``freecad_polarfill`` and ``TestPolarFill`` import
# from here.  Registering the unit-test module makes
# ``freecadcmd -t TestPolarFill`` and the Test workbench find our tests.
import FreeCAD

if "TestPolarFill" not in FreeCAD.__unit_test__:
    FreeCAD.__unit_test__ += ["TestPolarFill"]
