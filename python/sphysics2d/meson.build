# Every Python file of the package's top level, listed so that the wheel
# holds exactly these; each subpackage lists its own.
python_sources = files(
  '__init__.py',
  '__main__.py',
  '_version.py',
  'core.py',
  'limits.py',
  'options.py',
  'paths.py',
  'runner.py',
  'simulation.py',
  'sweep.py',
  'thread_policy.py',
)
py.install_sources(python_sources, subdir: 'sphysics2d')

subdir('input')
subdir('io')
subdir('analysis')
subdir('plotting')
subdir('cli')
