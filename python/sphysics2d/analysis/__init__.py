"""Numbers from runs.

* :mod:`.measures`: fronts, surfaces, runouts, deposits and totals of
  particle states (plain arrays in, numbers out);
* :mod:`.compare`: two runs side by side (fields, DT, ENERGY);
* :mod:`.reports`: the accuracy and stability reports (runs, then tables
  and figures).

Importing this package imports none of its modules.
"""
