# The numerical core, compiled once; the extension and Fortran tests link it.
# Its folders: docs/fortran_map.md.
build_conf = configuration_data()
build_conf.set('OPTIONAL_PHYSICS',
               get_option('optional_physics') ? '.true.' : '.false.')
build_options_src = configure_file(input: 'core/build_options.f90.in',
                                   output: 'build_options.f90',
                                   configuration: build_conf)
# each option's allowed values, from the one table the Python side and the
# docs read (python/sphysics2d/options.py)
option_table_src = custom_target('option_table',
  input: ['core/gen_option_table.py',
          meson.project_source_root() / 'python/sphysics2d/options.py'],
  output: 'option_table.f90',
  command: [py, '@INPUT0@', '@INPUT1@', '@OUTPUT@'])
# the working real kind: the core is compiled in double precision and, for
# the per-run option precision = "single", once more in single precision
kinds_src = {}
foreach prec : [['double', 'real64', '2'], ['single', 'real32', '1']]
  kinds_conf = configuration_data()
  kinds_conf.set('PRECISION_NAME', prec[0])
  kinds_conf.set('WORKING_REAL', prec[1])
  kinds_conf.set('PRECISION_CODE', prec[2])
  kinds_src += {prec[0]: configure_file(input: 'core/kinds.f90.in',
                                        output: 'kinds_' + prec[0] + '.f90',
                                        configuration: kinds_conf)}
endforeach
core_sources = [build_options_src, option_table_src] + files(
  # core: error codes, threads, the particles, the options
  'core/status.f90',
  omp_dep.found() ? 'core/threads_openmp.f90' : 'core/threads_serial.f90',
  'core/particles.f90',
  # models: kernels and the material laws
  'models/kernels.f90',
  'models/eos.f90',
  'models/rheology.f90',
  'models/pore_pressure.f90',
  # terms: what one pair of particles contributes (pair_terms.inc is
  # included by sweep/pair_loops.inc, which sweep/sweep.f90 includes)
  'terms/riemann.f90',
  # sweep: neighbours, the sweep's plan, its machinery and pair loops
  'sweep/neighbours.f90',
  'sweep/sweep_plan.f90',
  'sweep/mdbc.f90',
  'sweep/sweep.f90',
  'schemes/linear_solve.f90',
  'schemes/implicit_viscous.f90',
  'schemes/filters.f90',
  'core/config.f90',
  # geometry: walls, prescribed motions, floating bodies
  'geometry/moving_boundaries.f90',
  'geometry/boundaries.f90',
  'geometry/floating_bodies.f90',
  # schemes: the simulation object, the stepping schemes, the run loop
  'schemes/simulation.f90',
  'schemes/time_schemes.f90',
  'schemes/run_loop.f90',
  # io: checkpoints; api: the surface f2py wraps
  'io/checkpoint.f90',
  'api/api.f90',
)
# the tests' probes (double core only)
testing_source = files('api/testing.f90')
# the modules f2py wraps: the API, and in the double core the tests' probes
api_source = files('api/api.f90', 'api/testing.f90')
api_source_single = files('api/api.f90')

# each library keeps its modules in its own folder, so the two builds of
# the same modules do not meet
libs = {}
foreach prec : ['double', 'single']
  libs += {prec: static_library(
    prec == 'double' ? 'sphcore' : 'sphcore_single',
    [kinds_src[prec]] + core_sources
      + (prec == 'double' ? testing_source : []),
    fortran_args: core_args,
    include_directories: include_directories('terms'),
    dependencies: omp_dep,
    pic: true)}
endforeach
sphcore = libs['double']
sphcore_single = libs['single']
