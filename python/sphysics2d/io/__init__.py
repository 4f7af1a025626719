"""Files: what a run writes, what is read back.

* :mod:`.sphysics_io`: the original SPHysics2D's file formats (PART, DT,
  ENERGY, INDAT, ...), byte for byte;
* :mod:`.outputs`: the writers a run calls (the original's files, our HDF5
  run file, the run summary, checkpoints); :mod:`.vtkhdf`: VTKHDF for
  ParaView;
* :mod:`.restart`: exact checkpoints and the original's restart;
* :mod:`.dataset`: any run as an xarray Dataset (``sphysics2d.load``).

Importing this package imports none of its modules.
"""
