# The numerical core, compiled once; the extension and Fortran tests link it.
build_conf = configuration_data()
build_conf.set('OPTIONAL_PHYSICS',
               get_option('optional_physics') ? '.true.' : '.false.')
build_options_src = configure_file(input: 'build_options.f90.in',
                                   output: 'build_options.f90',
                                   configuration: build_conf)
# each option's allowed values, from the one table the Python side and the
# docs read (python/sphysics2d/options.py)
option_table_src = custom_target('option_table',
  input: ['gen_option_table.py',
          meson.project_source_root() / 'python/sphysics2d/options.py'],
  output: 'option_table.f90',
  command: [py, '@INPUT0@', '@INPUT1@', '@OUTPUT@'])
core_sources = [build_options_src, option_table_src] + files(
  'kinds.f90',
  'status.f90',
  omp_dep.found() ? 'threads_openmp.f90' : 'threads_serial.f90',
  'kernels.f90',
  'eos.f90',
  'riemann.f90',
  'rheology.f90',
  'pore_pressure.f90',
  'particles.f90',
  'neighbours.f90',
  'stiff_solver.f90',
  'sweep/sweep_plan.f90',
  'sweep/pair_loops.f90',
  'sweep/sweep.f90',
  'schemes/implicit_viscous.f90',
  'filters.f90',
  'config.f90',
  'bodies.f90',
  'boundaries.f90',
  'floating_bodies.f90',
  'schemes/simulation.f90',
  'schemes/time_schemes.f90',
  'solver.f90',
  'checkpoint.f90',
  'api.f90',
)
api_source = files('api.f90')

sphcore = static_library('sphcore', core_sources,
  fortran_args: core_args,
  include_directories: include_directories('terms'),
  dependencies: omp_dep,
  pic: true)
