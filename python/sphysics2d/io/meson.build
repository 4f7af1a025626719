# Every Python file of sphysics2d.io, listed so that the wheel holds exactly these.
py.install_sources(files(
  '__init__.py',
  'dataset.py',
  'outputs.py',
  'restart.py',
  'sphysics_io.py',
  'vtkhdf.py',
), subdir: 'sphysics2d/io')
