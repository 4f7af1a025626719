# Every Python file of the package, listed so that the wheel holds exactly these.
python_sources = files(
  '__init__.py',
  '__main__.py',
  'analysis.py',
  'builder.py',
  'case.py',
  'casefile.py',
  'cli.py',
  'compare.py',
  'core.py',
  'figures.py',
  'generator.py',
  'granular_analysis.py',
  'outputs.py',
  'paths.py',
  'plot.py',
  'reports.py',
  'scenes.py',
  'simulation.py',
  'sphysics_bridge.py',
  'sphysics_io.py',
)
py.install_sources(python_sources, subdir: 'sphysics2d')
