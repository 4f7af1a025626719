# Every Python file of sphysics2d.cli, listed so that the wheel holds exactly these.
py.install_sources(files(
  '__init__.py',
  'common.py',
  'info.py',
  'results.py',
  'run.py',
  'studies.py',
), subdir: 'sphysics2d/cli')
