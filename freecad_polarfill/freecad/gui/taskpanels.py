"""Task panels: edit a fill's options with a live preview; OK keeps, Cancel undoes.

The caller opens the document transaction before showing the panel (the
command does, around the creation of the object, so that creation and edits
are one undo step); ``accept`` commits it and ``reject`` aborts it.
"""
import FreeCAD
import FreeCADGui
from PySide import QtGui

from ..features import FILL_METHODS, report_of


def report_text(obj):
    """A short multi-line summary of a fill's report for panels and dialogs."""
    rep = report_of(obj)
    if not rep:
        return "no result yet"
    lines = [f"G0 max: {rep.get('g0_max', float('nan')):.3g}",
             f"G1 max: {rep.get('g1_max_deg', float('nan')):.3g} deg",
             f"G2 max: {rep.get('g2_max_rel', float('nan')):.3g} (relative)",
             f"min weight: {rep.get('min_weight', float('nan'))}",
             f"time: {rep.get('seconds', float('nan')):.3g} s"]
    return "\n".join(lines)


class FillTaskPanel:
    """Options of a ``PolarFill::Fill`` object."""

    def __init__(self, obj):
        self.obj = obj
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("PolarFill options")
        layout = QtGui.QFormLayout(self.form)
        self.method = QtGui.QComboBox()
        self.method.addItems(list(FILL_METHODS))
        self.method.setCurrentIndex(FILL_METHODS.index(obj.Method))
        self.continuity = QtGui.QSpinBox()
        self.continuity.setRange(1, 2)
        self.continuity.setValue(obj.Continuity)
        self.degree = QtGui.QSpinBox()
        self.degree.setRange(5, 9)
        self.degree.setValue(obj.RadialDegree)
        self.tolerance = QtGui.QDoubleSpinBox()
        self.tolerance.setDecimals(3)
        self.tolerance.setRange(0.001, 10.0)
        self.tolerance.setValue(obj.AngularTolerance)
        self.status = QtGui.QLabel(report_text(obj))
        for label, widget in (("Method", self.method), ("Continuity (G)", self.continuity),
                              ("Radial degree", self.degree),
                              ("Angular tolerance (deg)", self.tolerance),
                              ("Result", self.status)):
            layout.addRow(label, widget)
        self.method.currentIndexChanged.connect(self.preview)
        self.continuity.valueChanged.connect(self.preview)
        self.degree.valueChanged.connect(self.preview)
        self.tolerance.valueChanged.connect(self.preview)

    def apply_options(self):
        self.obj.Method = FILL_METHODS[self.method.currentIndex()]
        self.obj.Continuity = self.continuity.value()
        self.obj.RadialDegree = self.degree.value()
        self.obj.AngularTolerance = self.tolerance.value()

    def preview(self, *args):
        """Live preview: recompute with the panel's options."""
        self.apply_options()
        self.obj.Document.recompute()
        ok = "Invalid" not in self.obj.State
        err = getattr(self.obj.Proxy, "last_error", "")
        self.status.setText(report_text(self.obj) if ok else f"failed: {err}")

    def accept(self):
        self.preview()
        doc = self.obj.Document
        if "Invalid" in self.obj.State:
            QtGui.QMessageBox.warning(None, "PolarFill", self.obj.Proxy.last_error)
            return False
        doc.commitTransaction()
        FreeCADGui.Control.closeDialog()
        return True

    def reject(self):
        doc = self.obj.Document
        doc.abortTransaction()
        doc.recompute()
        FreeCADGui.Control.closeDialog()
        return True

    def getStandardButtons(self):
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)
