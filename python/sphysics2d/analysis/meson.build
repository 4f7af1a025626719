# Every Python file of sphysics2d.analysis, listed so that the wheel holds exactly these.
py.install_sources(files(
  '__init__.py',
  'compare.py',
  'dambreak_data.py',
  'measures.py',
  'reports.py',
), subdir: 'sphysics2d/analysis')
