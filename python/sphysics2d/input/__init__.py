"""Cases: what a run starts from.

* :mod:`.casefile` reads an original SPHysics2D case file (``CaseN.txt``),
  :mod:`.generator` builds its particles as SPHYSICSgen_2D does and
  :mod:`.sphysics_bridge` hands them to the solver as the original solver
  reads them back;
* :mod:`.case` reads and checks our TOML cases (multi-phase scenes) and
  :mod:`.scenes` builds the validation problems and lattice scenes from
  Python;
* :mod:`.spec` holds what both formats give the solver.

Importing this package imports none of its modules (and never the compiled
core).
"""
