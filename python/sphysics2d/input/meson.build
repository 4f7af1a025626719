# Every Python file of sphysics2d.input, listed so that the wheel holds exactly these.
py.install_sources(files(
  '__init__.py',
  'case.py',
  'casefile.py',
  'generator.py',
  'scenes.py',
  'spec.py',
  'sphysics_bridge.py',
  'wall_ghosts.py',
), subdir: 'sphysics2d/input')
