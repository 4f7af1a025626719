project('sphysics2d', 'c', 'fortran',
  version: '0.1.0',
  license: 'GPL-3.0-or-later',
  meson_version: '>= 1.1.0',
  default_options: ['buildtype=release', 'b_ndebug=if-release',
                    'fortran_std=f2018'])

py = import('python').find_installation(pure: false)
py_dep = py.dependency()

# NumPy and f2py include folders, asked of the numpy that builds us
incdir_numpy = run_command(py,
  ['-c', 'import numpy; print(numpy.get_include())'], check: true
).stdout().strip()
incdir_f2py = run_command(py,
  ['-c', 'import numpy.f2py; print(numpy.f2py.get_include())'], check: true
).stdout().strip()
inc_np = include_directories(incdir_numpy, incdir_f2py)

# fortranobject.c is built once, as SciPy does
fortranobject_lib = static_library('_fortranobject',
  incdir_f2py / 'fortranobject.c',
  dependencies: py_dep,
  include_directories: inc_np,
  c_args: ['-Wno-unused-function'],
  gnu_symbol_visibility: 'hidden')
fortranobject_dep = declare_dependency(link_with: fortranobject_lib,
  include_directories: inc_np)

# Optimisation of the core.  -ffast-math is not used: the runtime guards
# test for NaN and Inf, and the comparison with the original wants IEEE
# arithmetic.  -fno-trapping-math only tells the compiler that no floating
# point exception traps (none does here), which lets it vectorise the
# masked pair loops (about 10 % on Case2); NaN and Inf keep their meaning.
# -march=native is the default, -Dnative=false gives a portable build.
fc = meson.get_compiler('fortran')
core_args = fc.get_supported_arguments(['-fopenmp-simd', '-fno-range-check',
                                        '-fno-trapping-math'])
if get_option('native')
  core_args += fc.get_supported_arguments(['-march=native'])
endif

# Threads (OpenMP): the pair sweep runs its chunks of cell rows or columns
# on all cores (`compute_rates` in fortran/sweep/sweep.f90); the sums are added
# in the same order for any number of threads, so the results do not
# depend on it.  -Dopenmp=disabled builds the serial core.
omp_dep = dependency('openmp', language: 'fortran',
                     required: get_option('openmp'))

subdir('fortran')

# the extension modules: _core (double precision, with the tests' probes)
# and _core_single (the same core in single precision, precision = "single")
foreach ext : [['_core', api_source, sphcore],
               ['_core_single', api_source_single, sphcore_single]]
  f2py_out = custom_target(ext[0] + '_f2py',
    input: ext[1],
    output: [ext[0] + 'module.c', ext[0] + '-f2pywrappers2.f90'],
    command: [py, '-m', 'numpy.f2py', '@INPUT@', '-m', ext[0], '--lower',
              '--build-dir', '@OUTDIR@'])

  py.extension_module(ext[0],
    [f2py_out],
    c_args: ['-Wno-unused-function', '-Wno-missing-field-initializers'],
    fortran_args: core_args,
    link_with: ext[2],
    link_language: 'fortran',
    dependencies: [fortranobject_dep, py_dep, omp_dep],
    install: true,
    subdir: 'sphysics2d')
endforeach

subdir('python/sphysics2d')

# the bundled cases travel with the package (sphysics2d/cases)
py.install_sources(files(
  'cases/README.md',
  'cases/README_toml.md',
  'cases/dambreak_box.txt',
  'cases/dambreak_wet_bed_gate.txt',
  'cases/granular_collapse_lajeunesse.toml',
  'cases/granular_collapse_lajeunesse_coarse.toml',
  'cases/dambreak_movable_bed_spinewine.toml',
  'cases/dambreak_movable_bed_spinewine_coarse.toml',
  'cases/dambreak_fixed_bed_spinewine_coarse.toml',
  'cases/sweep_example.toml',
), subdir: 'sphysics2d/cases')
