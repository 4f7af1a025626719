"""Pictures (matplotlib, imported only when one is drawn).

* :mod:`.pictures`: one particle state as a PNG (a live run, a PART file);
* :mod:`.figures`: the figures of a granular collapse or a dam break over a
  movable bed from its HDF5 run file, against their references.

Importing this package imports none of its modules.
"""
