"""FreeCAD adapter: Part <-> kernel conversion, hole finding, jets, features."""
