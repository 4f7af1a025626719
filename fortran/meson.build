# The numerical core, compiled once; the extension and Fortran tests link it.
core_sources = files(
  'kinds.f90',
  'status.f90',
  'kernels.f90',
  'eos.f90',
  'rheology.f90',
  'rheology.f90',
  'particles.f90',
  'neighbours.f90',
  'forces.f90',
  'filters.f90',
  'config.f90',
  'bodies.f90',
  'boundaries.f90',
  'floating_bodies.f90',
  'integrators.f90',
  'solver.f90',
  'api.f90',
)
api_source = files('api.f90')

sphcore = static_library('sphcore', core_sources,
  fortran_args: core_args,
  pic: true)
