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
    """Options of a PolarFill fill object (``PolarFill::Fill`` or ``::ReplaceFace``).

    Shows a row for each option property the object has, so one panel serves
    both kinds of fill.
    """

    def __init__(self, obj):
        self.obj = obj
        self.form = QtGui.QWidget()
        self.form.setWindowTitle("PolarFill options")
        layout = QtGui.QFormLayout(self.form)
        self.widgets = {}
        for prop, label, make in (("Method", "Method", self._method),
                                  ("Continuity", "Continuity (G)", lambda: self._spin(1, 2)),
                                  ("RadialDegree", "Radial degree", lambda: self._spin(5, 9)),
                                  ("AngularTolerance", "Angular tolerance (deg)", self._tolerance)):
            if hasattr(obj, prop):
                widget, signal = make()
                self._set(widget, getattr(obj, prop))
                signal(widget).connect(self.preview)
                self.widgets[prop] = widget
                layout.addRow(label, widget)
        self.status = QtGui.QLabel(report_text(obj))
        layout.addRow("Result", self.status)

    @staticmethod
    def _method():
        box = QtGui.QComboBox()
        box.addItems(list(FILL_METHODS))
        return box, lambda w: w.currentIndexChanged

    @staticmethod
    def _spin(lo, hi):
        spin = QtGui.QSpinBox()
        spin.setRange(lo, hi)
        return spin, lambda w: w.valueChanged

    @staticmethod
    def _tolerance():
        spin = QtGui.QDoubleSpinBox()
        spin.setDecimals(3)
        spin.setRange(0.001, 10.0)
        return spin, lambda w: w.valueChanged

    @staticmethod
    def _set(widget, value):
        if isinstance(widget, QtGui.QComboBox):
            widget.setCurrentIndex(FILL_METHODS.index(value))
        else:
            widget.setValue(value)

    def apply_options(self):
        for prop, widget in self.widgets.items():
            value = FILL_METHODS[widget.currentIndex()] if isinstance(widget, QtGui.QComboBox) \
                else widget.value()
            if getattr(self.obj, prop) != value:
                setattr(self.obj, prop, value)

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
