# Every Python file of sphysics2d.plotting, listed so that the wheel holds exactly these.
py.install_sources(files(
  '__init__.py',
  'figures.py',
  'pictures.py',
), subdir: 'sphysics2d/plotting')
