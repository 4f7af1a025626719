!> Run options and the constants derived from them.
!>
!> Options are set by name from Python (`api`), checked once in
!> `config_finalise`, and turned into the parameters of each part of the
!> step (kernel, EOS, force sweep), so that hot loops never look at them.
module config
    use kinds, only: wp, ip, WORKING_PRECISION
    use status, only: SPH_OK, SPH_VALUE_ERROR, set_error
    use kernels, only: kernel_t, kernel_init, kernel_valid
    use eos, only: eos_t, EOS_TAIT
    use sweep_plan, only: force_params_t, plan_sweep, VISC_ARTIFICIAL, &
                          VISC_LAMINAR, VISC_SPS, VISC_GRANULAR, &
                          BC_REPULSIVE, FP_MAX_PHASES
    use rheology, only: granular_t
    use filters, only: FILTER_NONE, FILTER_SHEPARD, FILTER_MLS
    use riemann, only: RIEMANN_NONE, RIEMANN_VILA, RIEMANN_PARSHIKOV
    use build_options, only: OPTIONAL_PHYSICS
    use option_table, only: int_option_problem, real_option_problem
    implicit none
    private
    public :: config_t, phase_t, config_set_int, config_set_real, &
              config_finalise, phase_set_real, phase_set_int, MAX_PHASES, &
              pore_water_density, &
              ALG_PREDICTOR_CORRECTOR, ALG_SYMPLECTIC, ALG_VERLET, ALG_BEEMAN, &
              BC_DALRYMPLE, &
              BC_REPULSIVE

    integer(ip), parameter :: ALG_PREDICTOR_CORRECTOR = 1
    integer(ip), parameter :: ALG_VERLET = 2
    integer(ip), parameter :: ALG_SYMPLECTIC = 3
    integer(ip), parameter :: ALG_BEEMAN = 4
    integer(ip), parameter :: BC_DALRYMPLE = 2   !< dynamic boundaries

    integer(ip), parameter :: MAX_PHASES = FP_MAX_PHASES

    !> One fluid phase of a multi-phase scene (model.md 2-3): its own
    !> equation of state and constitutive model.
    type :: phase_t
        type(eos_t) :: eos
        logical :: granular = .false.   !< mu(I) material, else Newtonian
        real(wp) :: nu = 1.0e-6_wp      !< kinematic viscosity (Newtonian)
        type(granular_t) :: material    !< mu(I) parameters (granular)
    end type phase_t

    type :: config_t
        ! -- options (SPHysics names in comments) --
        integer(ip) :: kernel = 5              !< i_kernel
        integer(ip) :: algorithm = 1           !< i_algorithm
        integer(ip) :: density_filter = 0      !< i_densityFilter
        integer(ip) :: ndt_filter = 30         !< ndt_FilterPerform
        integer(ip) :: viscosity = 1           !< i_viscos
        integer(ip) :: bc = BC_DALRYMPLE       !< iBC
        integer(ip) :: ndt_dbc = 1             !< ndt_DBCPerform
        integer(ip) :: ndt_verlet = 40         !< ndt_VerletPerform
        integer(ip) :: kernel_correction = 0   !< i_kernelcorrection (0, 1)
        integer(ip) :: vorticity = 0           !< i_vort: VORT files
        integer(ip) :: eos_kind = 1            !< i_EoS: 1 Tait, 2 ideal gas,
                                               !! 3 Morris
        integer(ip) :: variable_dt = 1         !< ivar_dt
        !> 1: positions held in single precision, as the original's default
        !> build (its "Precision of XYZ variables" = 1); 2: double
        integer(ip) :: position_precision = 2
        !> the arithmetic of the run: 2 double, 1 single (the core built in
        !> single precision, `kinds`); a core runs only its own
        integer(ip) :: precision = 2
        integer(ip) :: periodic_x = 0          !< i_periodicOBs(1)
        integer(ip) :: riemann = 0             !< iRiemannSolver: 0 none,
                                               !! 1 Vila, 2 Parshikov
        integer(ip) :: tvd = 0                 !< iTVD: MUSCL + limiter
        real(wp) :: beta_lim = 1               !< beta_lim (beta-minmod)
        real(wp) :: h = 0                      !< smoothing length
        real(wp) :: rho0 = 1000, gamma = 7, b = 0   !< Tait constants
        real(wp) :: alpha = 0                  !< viscos_val (artificial)
        real(wp) :: nu = 1.0e-6_wp             !< viscos_val (laminar, SPS)
        real(wp) :: wall_visc = 0              !< visc_wall (repulsive BC)
        real(wp) :: h_swl = 1                  !< h_SWL (repulsive BC)
        real(wp) :: coef = 10                  !< sound speed coefficient
        real(wp) :: sps_dp = 0                 !< SPS length sqrt(dx^2+dz^2)/2
        !> eta of the pair terms' 1 / (r^2 + eta^2), in units of h (SPHysics
        !> 0.1; its bias of the viscous terms does not fall with dx)
        real(wp) :: eta_h = 0.1_wp
        real(wp) :: period_gap = 0             !< periodic: vnorm_mass dx
        !> vnorm_mass: 1 for an SC, 0.5 for a BCC lattice; scales the
        !> repulsive forces of a scene with floating bodies, as the original
        real(wp) :: vnorm_mass = 1
        ! -- mu(I) granular material (viscosity = 4) --
        type(granular_t) :: granular
        real(wp) :: c_nu = 0.125_wp            !< dt <= c_nu h^2 / nu_max
        !> delta-SPH density diffusion coefficient (Molteni & Colagrossi
        !> 2009, without its hydrostatic part as Fourtakas et al. 2019),
        !> single-phase granular scenes; 0: off
        real(wp) :: density_diffusion = 0
        !> the granular viscous term: 1 the paper's (the laminar term with
        !> the harmonic mean of the particle viscosities, eq. 17, which is
        !> div(eta grad v)); 2 the divergence of the whole stress
        !> eta (grad v + grad v^T): that plus div(eta grad v^T)
        integer(ip) :: granular_form = 1
        !> 1: the granular viscous term implicit in the velocity (conjugate
        !> gradients each step), so that eta_max does not set the time
        !> step; symplectic stepping, single-phase granular scenes
        integer(ip) :: viscous_implicit = 0
        real(wp) :: implicit_tol = 1.0e-8_wp   !< |r| / |b| of that solve, in M^-1 norm
        integer(ip) :: implicit_maxit = 2000   !< its iteration limit
        !> relaxation factor of that solve's SSOR preconditioner
        real(wp) :: implicit_omega = 1.7_wp
        ! -- multi-phase scenes (phases set, nphase >= 1) --
        integer(ip) :: nphase = 0
        type(phase_t) :: phases(MAX_PHASES)
        real(wp) :: interface_k = 0.05_wp      !< Grenier K (model.md eq. 10)
        integer(ip) :: owen = 1                !< Owen mixture viscosity
        !> P_back in the sediment EOS: 0 off, 1 the initial water column's
        !> (held fixed, as the paper), 2 the water column above it now
        !> (module pore_pressure)
        integer(ip) :: backpressure = 0
        !> no-slip walls for viscous terms (mirrored velocity); default on
        !> for granular and multi-phase scenes, off (as SPHysics) otherwise
        integer(ip) :: noslip_walls = -1
        !> modified dynamic boundaries (English et al. 2022, `mdbc`): 0 off
        !> (SPHysics' dynamic boundaries), 1 no-slip, 2 free slip
        integer(ip) :: mdbc = 0
        real(wp) :: eps_xsph = 0.5_wp          !< eps
        real(wp) :: cfl = 0.2_wp               !< CFL_number
        real(wp) :: dt = 1.0e-4_wp             !< initial / fixed dt
        real(wp) :: tmax = 1, out = 0.01_wp, trec_ini = 0
        real(wp) :: dtrec_det = 0, t_sta_det = 0, t_end_det = -1
        real(wp) :: gravity = 9.81_wp          !< g, acting in -z
        real(wp) :: body_force_x = 0           !< a body force along x (m/s^2)
        ! -- runtime guards --
        real(wp) :: rho_min_ratio = 0.5_wp     !< stop if fluid rho/rho0 below
        real(wp) :: rho_max_ratio = 2.0_wp     !< stop if fluid rho/rho0 above
        real(wp) :: max_lost_fraction = 0.1_wp !< stop if more fluid is lost
        real(wp) :: dt_min = 0                 !< stop if dt falls below
        !> stop if the fluid's mechanical energy grows by more than this
        !> fraction of its initial value (potential energy measured from the
        !> lowest fluid particle); 0 switches the guard off; the default (-1)
        !> is 0.25, and off where something does work on the fluid (a body
        !> force along x, paddles, wedges, floating bodies)
        real(wp) :: max_energy_growth = -1
        ! -- derived --
        type(kernel_t) :: ker
        type(eos_t) :: eos
        type(force_params_t) :: fp
    end type config_t

contains

    !> Set integer option `name`; unknown names are an error.
    subroutine config_set_int(c, name, value, stat, errmsg)
        type(config_t), intent(inout) :: c
        character(len=*), intent(in) :: name
        integer(ip), intent(in) :: value
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        call check_int(name, value, stat, errmsg)
        if (stat /= SPH_OK) return
        select case (name)
        case ('kernel'); c%kernel = value
        case ('algorithm'); c%algorithm = value
        case ('density_filter'); c%density_filter = value
        case ('ndt_filter'); c%ndt_filter = value
        case ('viscosity'); c%viscosity = value
        case ('bc'); c%bc = value
        case ('ndt_dbc'); c%ndt_dbc = value
        case ('ndt_verlet'); c%ndt_verlet = value
        case ('eos'); c%eos_kind = value
        case ('kernel_correction'); c%kernel_correction = value
        case ('vorticity'); c%vorticity = value
        case ('variable_dt'); c%variable_dt = value
        case ('position_precision'); c%position_precision = value
        case ('precision'); c%precision = value
        case ('periodic_x'); c%periodic_x = value
        case ('riemann'); c%riemann = value
        case ('tvd'); c%tvd = value
        case ('owen'); c%owen = value
        case ('backpressure'); c%backpressure = value
        case ('noslip_walls'); c%noslip_walls = value
        case ('mdbc'); c%mdbc = value
        case ('viscous_implicit'); c%viscous_implicit = value
        case ('granular_form'); c%granular_form = value
        case ('implicit_maxit'); c%implicit_maxit = value
        case default
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'unknown integer option "'//name//'"')
        end select
    end subroutine config_set_int

    !> Set real option `name`; unknown names are an error.
    subroutine config_set_real(c, name, value, stat, errmsg)
        type(config_t), intent(inout) :: c
        character(len=*), intent(in) :: name
        real(wp), intent(in) :: value
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        call check_real(name, value, stat, errmsg)
        if (stat /= SPH_OK) return
        select case (name)
        case ('h'); c%h = value
        case ('rho0'); c%rho0 = value
        case ('gamma'); c%gamma = value
        case ('b'); c%b = value
        case ('alpha'); c%alpha = value
        case ('nu'); c%nu = value
        case ('wall_visc'); c%wall_visc = value
        case ('h_swl'); c%h_swl = value
        case ('coef'); c%coef = value
        case ('sps_dp'); c%sps_dp = value
        case ('eta_h'); c%eta_h = value
        case ('period_gap'); c%period_gap = value
        case ('vnorm_mass'); c%vnorm_mass = value
        case ('mu_s'); c%granular%mu_s = value
        case ('mu_2'); c%granular%mu_2 = value
        case ('i0'); c%granular%i0 = value
        case ('grain_d'); c%granular%d = value
        case ('grain_rho'); c%granular%rho_s = value
        case ('alpha_r'); c%granular%alpha_r = value
        case ('eta_max'); c%granular%eta_max = value
        case ('c_nu'); c%c_nu = value
        case ('density_diffusion'); c%density_diffusion = value
        case ('implicit_tol'); c%implicit_tol = value
        case ('implicit_omega'); c%implicit_omega = value
        case ('interface_k'); c%interface_k = value
        case ('eps_xsph'); c%eps_xsph = value
        case ('cfl'); c%cfl = value
        case ('dt'); c%dt = value
        case ('tmax'); c%tmax = value
        case ('out'); c%out = value
        case ('trec_ini'); c%trec_ini = value
        case ('dtrec_det'); c%dtrec_det = value
        case ('t_sta_det'); c%t_sta_det = value
        case ('t_end_det'); c%t_end_det = value
        case ('gravity'); c%gravity = value
        case ('body_force_x'); c%body_force_x = value
        case ('rho_min_ratio'); c%rho_min_ratio = value
        case ('rho_max_ratio'); c%rho_max_ratio = value
        case ('max_lost_fraction'); c%max_lost_fraction = value
        case ('dt_min'); c%dt_min = value
        case ('max_energy_growth'); c%max_energy_growth = value
        case ('beta_lim'); c%beta_lim = value
        case default
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'unknown real option "'//name//'"')
        end select
    end subroutine config_set_real

    !> Set real option `name` of phase k (1..MAX_PHASES).
    subroutine phase_set_real(c, k, name, value, stat, errmsg)
        type(config_t), intent(inout) :: c
        integer(ip), intent(in) :: k
        character(len=*), intent(in) :: name
        real(wp), intent(in) :: value
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        stat = SPH_OK
        if (k < 1 .or. k > MAX_PHASES) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'phase index '// &
                           'must be 1 to 4')
            return
        end if
        call check_real(name, value, stat, errmsg)
        if (stat /= SPH_OK) return
        associate (ph => c%phases(k))
            select case (name)
            case ('rho0'); ph%eos%rho0 = value
            case ('b'); ph%eos%b = value
            case ('gamma'); ph%eos%gamma = value
            case ('nu'); ph%nu = value
            case ('mu_s'); ph%material%mu_s = value
            case ('mu_2'); ph%material%mu_2 = value
            case ('i0'); ph%material%i0 = value
            case ('grain_d'); ph%material%d = value
            case ('grain_rho'); ph%material%rho_s = value
            case ('alpha_r'); ph%material%alpha_r = value
            case ('eta_max'); ph%material%eta_max = value
            case default
                call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                               'unknown real phase option "'//name//'"')
            end select
        end associate
        c%nphase = max(c%nphase, k)
    end subroutine phase_set_real

    !> Set integer option `name` of phase k: 'granular' (0/1).
    subroutine phase_set_int(c, k, name, value, stat, errmsg)
        type(config_t), intent(inout) :: c
        integer(ip), intent(in) :: k
        character(len=*), intent(in) :: name
        integer(ip), intent(in) :: value
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        stat = SPH_OK
        if (k < 1 .or. k > MAX_PHASES) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'phase index '// &
                           'must be 1 to 4')
            return
        end if
        call check_int(name, value, stat, errmsg)
        if (stat /= SPH_OK) return
        select case (name)
        case ('granular'); c%phases(k)%granular = value /= 0
        case default
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'unknown integer phase option "'//name//'"')
        end select
        c%nphase = max(c%nphase, k)
    end subroutine phase_set_int

    !> An integer option's value against the option table (options.py).
    subroutine check_int(name, value, stat, errmsg)
        character(len=*), intent(in) :: name
        integer(ip), intent(in) :: value
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        character(len=:), allocatable :: why
        character(len=24) :: shown
        stat = SPH_OK
        why = int_option_problem(name, value)
        if (len(why) == 0) return
        write (shown, '(i0)') value
        call set_error(stat, errmsg, SPH_VALUE_ERROR, 'option '//name// &
                       ' = '//trim(shown)//': '//why)
    end subroutine check_int

    !> A real option's value against the option table (options.py).
    subroutine check_real(name, value, stat, errmsg)
        character(len=*), intent(in) :: name
        real(wp), intent(in) :: value
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        character(len=:), allocatable :: why
        character(len=32) :: shown
        stat = SPH_OK
        why = real_option_problem(name, value)
        if (len(why) == 0) return
        write (shown, '(es14.6e3)') value
        call set_error(stat, errmsg, SPH_VALUE_ERROR, 'option '//name// &
                       ' = '//trim(adjustl(shown))//': '//why)
    end subroutine check_real

    !> Check the options and derive the constants of each part.
    subroutine config_finalise(c, stat, errmsg)
        type(config_t), intent(inout) :: c
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        character(len=200) :: buf
        integer(ip) :: k
        stat = SPH_OK
        if (.not. kernel_valid(c%kernel)) then
            write (buf, '(a,i0)') 'kernel must be 1, 2, 3 or 5; got ', c%kernel
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (c%algorithm < 1 .or. c%algorithm > 4) then
            write (buf, '(a,i0)') 'time stepping must be 1 (predictor-'// &
                'corrector), 2 (Verlet), 3 (symplectic) or 4 (Beeman); got ', &
                c%algorithm
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (c%algorithm == ALG_VERLET .and. c%ndt_verlet < 1) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'ndt_VerletPerform must be >= 1')
            return
        end if
        if (all(c%density_filter /= [FILTER_NONE, FILTER_SHEPARD, &
                                     FILTER_MLS])) then
            write (buf, '(a,i0)') 'density filter must be 0, 1 or 2; got ', &
                c%density_filter
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (all(c%viscosity /= [VISC_ARTIFICIAL, VISC_LAMINAR, VISC_SPS, &
                                VISC_GRANULAR])) then
            write (buf, '(a,i0)') 'viscosity must be 1 (artificial), 2 '// &
                '(laminar), 3 (laminar + SPS) or 4 (mu(I) granular); got ', &
                c%viscosity
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (c%bc /= BC_DALRYMPLE .and. c%bc /= BC_REPULSIVE) then
            write (buf, '(a,i0)') 'boundary condition must be 1 '// &
                '(repulsive) or 2 (dynamic); got ', c%bc
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (c%viscosity == VISC_GRANULAR) then
            associate (m => c%granular)
                if (.not. (m%mu_s >= 0 .and. m%mu_2 >= m%mu_s .and. &
                           m%i0 > 0 .and. m%d > 0 .and. m%rho_s > 0 .and. &
                           m%alpha_r > 0 .and. m%eta_max > 0 .and. &
                           c%c_nu > 0)) then
                    write (buf, '(a,8es10.2)') 'mu(I) needs 0 <= mu_s <= '// &
                        'mu_2 and positive I0, d, rho_s, alpha_r, eta_max, '// &
                        'c_nu; got', m%mu_s, m%mu_2, m%i0, m%d, m%rho_s, &
                        m%alpha_r, m%eta_max, c%c_nu
                    call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf))
                    return
                end if
            end associate
        end if
        if (.not. c%density_diffusion >= 0) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'density_diffusion must be >= 0')
            return
        end if
        if (c%density_diffusion > 0 .and. c%riemann /= RIEMANN_NONE) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'density_diffusion '// &
                           'is not for the Riemann solvers (their own '// &
                           'dissipation does its work): set riemann 0')
            return
        end if
        if (c%density_diffusion > 0 .and. c%eos_kind /= EOS_TAIT) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'density_diffusion '// &
                           'needs the Tait equation of state (eos 1): its '// &
                           'hydrostatic correction is Tait''s')
            return
        end if
        if (c%mdbc /= 0) then
            if (c%bc /= BC_DALRYMPLE) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'mdbc '// &
                               'modifies dynamic boundaries: it needs bc 2')
                return
            end if
            if (c%riemann /= RIEMANN_NONE .or. c%eos_kind /= EOS_TAIT) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'mdbc needs '// &
                               'the Tait equation of state (eos 1) and no '// &
                               'Riemann solver (riemann 0)')
                return
            end if
            if (c%noslip_walls == 1) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'mdbc sets '// &
                               'the walls'' velocity itself (1 no-slip, 2 '// &
                               'free slip): leave noslip_walls unset')
                return
            end if
        end if
        if (c%granular_form /= 1 .and. c%granular_form /= 2) then
            write (buf, '(a,i0)') 'granular_form must be 1 (the paper''s '// &
                'laminar term) or 2 (the whole stress); got ', c%granular_form
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (c%granular_form == 2 .and. (c%viscosity /= VISC_GRANULAR .or. &
                                        c%nphase > 0)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'granular_form 2 '// &
                           'is for single-phase granular scenes (viscosity 4)')
            return
        end if
        if (c%viscous_implicit /= 0 .and. c%viscous_implicit /= 1) then
            write (buf, '(a,i0)') 'viscous_implicit must be 0 or 1; got ', &
                c%viscous_implicit
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (c%viscous_implicit == 1 .and. (c%viscosity /= VISC_GRANULAR &
            .or. c%algorithm /= ALG_SYMPLECTIC)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'the implicit '// &
                           'granular viscosity is for granular and '// &
                           'multi-phase scenes (viscosity 4) with '// &
                           'symplectic stepping')
            return
        end if
        if (c%viscous_implicit == 1 .and. .not. (c%implicit_tol > 0 .and. &
                                                 c%implicit_maxit > 0)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'the implicit '// &
                           'viscosity needs implicit_tol > 0 and '// &
                           'implicit_maxit > 0')
            return
        end if
        if (c%viscous_implicit == 1 .and. .not. (c%implicit_omega > 0 .and. &
                                                 c%implicit_omega < 2)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'the implicit '// &
                           'viscosity''s SSOR factor implicit_omega must be '// &
                           'in (0, 2)')
            return
        end if
        if (c%viscosity == VISC_SPS .and. .not. c%sps_dp > 0) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'SPS needs the particle spacing length sps_dp > 0')
            return
        end if
        if (c%bc == BC_REPULSIVE .and. .not. (c%h_swl > 0 .and. c%coef > 0)) &
            then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'repulsive '// &
                           'boundaries need h_swl > 0 and coef > 0')
            return
        end if
        if (c%position_precision /= 1 .and. c%position_precision /= 2) then
            write (buf, '(a,i0)') 'position precision must be 1 (single) '// &
                'or 2 (double); got ', c%position_precision
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (c%precision /= WORKING_PRECISION) then
            write (buf, '(a,i0,a)') 'precision ', c%precision, ' is run by '// &
                'the other build of the core: this one computes in '// &
                trim(merge('single', 'double', WORKING_PRECISION == 1))
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (c%precision == 1 .and. c%riemann /= RIEMANN_NONE) then
            ! (measured: its star state's difference of sound speeds leaves
            ! Case6 and 7 several times their round-off from the original)
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'precision '// &
                           'single is for scenes without a Riemann solver '// &
                           '(riemann 0): the star state needs double')
            return
        end if
        if (c%precision == 1 .and. (c%viscosity == VISC_GRANULAR .or. &
                                    c%nphase > 0)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'precision '// &
                           'single is for water scenes: the granular and '// &
                           'two-phase scenes (and their implicit viscous '// &
                           'solve) compute in double')
            return
        end if
        if ((c%bc == BC_DALRYMPLE .and. c%ndt_dbc < 1) .or. &
            (c%density_filter > 0 .and. c%ndt_filter < 1)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'ndt_DBCPerform and ndt_FilterPerform must be >= 1')
            return
        end if
        if (.not. (c%h > 0 .and. c%rho0 > 0 .and. c%b > 0 .and. c%dt > 0 &
                   .and. c%out > 0 .and. c%cfl > 0 .and. c%gamma > 0)) then
            write (buf, '(a,7es11.3)') 'h, rho0, B, dt, out, CFL, gamma '// &
                'must be positive; got ', c%h, c%rho0, c%b, c%dt, c%out, &
                c%cfl, c%gamma
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (.not. c%gamma < 60) then
            ! (the density diffusion's power of rho takes |gamma - 2| < 64)
            write (buf, '(a,es11.3)') 'the exponent gamma of the equation '// &
                'of state must be below 60; got', c%gamma
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        call finalise_phases(c, stat, errmsg)
        if (stat /= SPH_OK) return
        call check_riemann(c, stat, errmsg)
        if (stat /= SPH_OK) return
        if (.not. OPTIONAL_PHYSICS .and. (c%viscosity /= VISC_ARTIFICIAL &
            .or. c%kernel_correction /= 0 .or. c%riemann /= RIEMANN_NONE &
            .or. c%nphase > 0 .or. c%vorticity /= 0)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'this core was '// &
                'built without the optional physics (-Doptional_physics='// &
                'false): artificial viscosity, no kernel correction, '// &
                'Riemann solver, phases or vorticity only')
            return
        end if
        c%ker = kernel_init(c%kernel, c%h)
        if (c%kernel_correction < 0 .or. c%kernel_correction > 2) then
            write (buf, '(a,i0)') 'kernel correction must be 0 (none), 1 '// &
                '(kernel correction) or 2 (kernel gradient correction); got ', &
                c%kernel_correction
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (c%kernel_correction == 2 .and. (c%viscosity == VISC_GRANULAR &
                                            .or. c%nphase > 0)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'the kernel '// &
                'gradient correction is for the SPHysics water models, not '// &
                'mu(I) or multi-phase scenes')
            return
        end if
        if (c%eos_kind < 1 .or. c%eos_kind > 3 .or. &
            (c%eos_kind /= 1 .and. c%nphase > 0)) then
            write (buf, '(a,i0)') 'equation of state must be 1 (Tait), 2 '// &
                '(ideal gas) or 3 (Morris), and Tait in multi-phase '// &
                'scenes; got ', c%eos_kind
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        c%eos%kind = c%eos_kind
        c%eos%rho0 = c%rho0
        c%eos%b = c%b
        c%eos%gamma = c%gamma
        c%eos%i_gamma = nint(c%gamma)
        c%eos%c0 = sqrt(c%gamma * c%b / c%rho0)
        c%fp%kernel = c%ker
        c%fp%viscosity = c%viscosity
        c%fp%alpha = c%alpha
        c%fp%nu = c%nu
        c%fp%bc = c%bc
        c%fp%eta2 = (c%eta_h * c%h)**2
        c%fp%gradients = c%viscosity == VISC_SPS .or. &
                         c%viscosity == VISC_GRANULAR .or. c%nphase > 0
        c%fp%multiphase = c%nphase > 0
        c%fp%interface_k = c%interface_k
        c%fp%owen = c%owen == 1
        c%fp%kernel_sums = c%kernel_correction == 1
        c%fp%kgc = c%kernel_correction == 2
        if (c%noslip_walls == -1) then
            c%noslip_walls = merge(1, 0, c%viscosity == VISC_GRANULAR &
                                   .and. c%mdbc == 0)
        end if
        c%fp%wall_factor = merge(2.0_wp, 1.0_wp, c%noslip_walls == 1)
        c%fp%delta_hc = c%density_diffusion * c%h
        do k = 1, c%nphase
            associate (ph => c%phases(k))
                c%fp%ph_dhc(k) = c%fp%delta_hc * ph%eos%c0
                c%fp%ph_rho0(k) = ph%eos%rho0
                c%fp%ph_gexp(k) = ph%eos%i_gamma - 2
                c%fp%ph_grc2(k) = c%gravity * (ph%eos%rho0 - merge( &
                    pore_water_density(c), 0.0_wp, ph%granular .and. &
                    c%backpressure > 0)) / ph%eos%c0**2
            end associate
        end do
        c%fp%rho0 = c%rho0
        c%fp%gamma = c%gamma
        c%fp%mdbc = c%mdbc
        c%fp%wall_eos = c%eos
        c%fp%viscous_implicit = c%viscous_implicit == 1
        c%fp%granular_full = c%viscosity == VISC_GRANULAR .and. &
                             c%granular_form == 2
        c%fp%material = c%granular
        c%fp%wall_visc = c%wall_visc
        c%fp%h_swl = c%h_swl
        c%fp%c0 = c%eos%c0
        c%fp%gravity = c%gravity
        c%fp%inv_beta = 10 / c%coef
        c%fp%rs%solver = c%riemann
        c%fp%rs%tvd = c%tvd == 1
        c%fp%rs%beta = c%beta_lim
        c%fp%rs%eos = c%eos
        if (c%riemann == RIEMANN_VILA) then
            ! as the original's Vila build: no wall viscosity, and the
            ! kernel-correction sums normalise nothing
            c%fp%wall_visc = 0
            c%fp%kernel_sums = .false.
        end if
        call plan_sweep(c%fp)
    end subroutine config_finalise

    !> The combinations the Riemann solvers run with (SPHysics2D's own
    !> limits: no artificial viscosity, no density filter, Vila only with
    !> predictor-corrector or symplectic stepping and without SPS); both
    !> need the repulsive boundaries whose pair terms the original wrote for
    !> them.
    subroutine check_riemann(c, stat, errmsg)
        type(config_t), intent(in) :: c
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        character(len=200) :: buf
        stat = SPH_OK
        if (c%riemann == RIEMANN_NONE) return
        if (c%riemann /= RIEMANN_VILA .and. c%riemann /= RIEMANN_PARSHIKOV) then
            write (buf, '(a,i0)') 'Riemann solver must be 0 (none), 1 (Vila) '// &
                'or 2 (Parshikov); got ', c%riemann
        else if (c%viscosity == VISC_ARTIFICIAL) then
            buf = 'a Riemann solver cannot be combined with artificial '// &
                  'viscosity (choose laminar viscosity)'
        else if (c%viscosity == VISC_GRANULAR .or. c%nphase > 0) then
            buf = 'the Riemann solvers are for single-phase Newtonian '// &
                  'fluids, not granular or multi-phase scenes'
        else if (c%density_filter /= FILTER_NONE) then
            buf = 'a Riemann solver is not combined with a density filter '// &
                  '(the original disables the filter)'
        else if (c%bc /= BC_REPULSIVE) then
            buf = 'the Riemann solvers need repulsive boundaries (iBC = 1)'
        else if (c%riemann == RIEMANN_VILA .and. c%algorithm /= &
                 ALG_PREDICTOR_CORRECTOR .and. c%algorithm /= ALG_SYMPLECTIC) &
            then
            buf = 'the conservative (Vila) form steps with predictor-'// &
                  'corrector or symplectic only'
        else if (c%riemann == RIEMANN_VILA .and. c%viscosity == VISC_SPS) then
            buf = 'the conservative (Vila) form has no SPS model (laminar '// &
                  'viscosity only)'
        else if (c%tvd /= 0 .and. c%tvd /= 1) then
            write (buf, '(a,i0)') 'TVD flag must be 0 or 1; got ', c%tvd
        else if (c%tvd == 1 .and. .not. (c%beta_lim >= 1 .and. &
                                         c%beta_lim <= 2)) then
            write (buf, '(a,es11.3)') 'beta_lim of the beta-minmod '// &
                'limiter must be in [1, 2]; got ', c%beta_lim
        else
            return
        end if
        call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf))
    end subroutine check_riemann

    !> Density of the pore water of a multi-phase scene: its first
    !> Newtonian (water) phase's rho0 (0 if it has none).
    pure real(wp) function pore_water_density(c) result(rho_w)
        type(config_t), intent(in) :: c
        integer(ip) :: k
        rho_w = 0
        do k = 1, c%nphase
            if (.not. c%phases(k)%granular) then
                rho_w = c%phases(k)%eos%rho0
                return
            end if
        end do
    end function pore_water_density

    !> Multi-phase scenes: each phase's sound speed, and the checks.
    subroutine finalise_phases(c, stat, errmsg)
        type(config_t), intent(inout) :: c
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: k
        character(len=200) :: buf
        stat = SPH_OK
        if (c%nphase == 0) return
        if (c%viscosity /= VISC_GRANULAR) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'a multi-phase '// &
                           'scene needs viscosity 4 (per-phase models)')
            return
        end if
        do k = 1, c%nphase
            associate (ph => c%phases(k))
                if (.not. (ph%eos%rho0 > 0 .and. ph%eos%b > 0 .and. &
                           ph%eos%gamma > 0 .and. ph%nu >= 0)) then
                    write (buf, '(a,i0,a,4es11.3)') 'phase ', k, ' needs '// &
                        'positive rho0, B, gamma and nu >= 0; got', &
                        ph%eos%rho0, ph%eos%b, ph%eos%gamma, ph%nu
                    call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf))
                    return
                end if
                if (.not. ph%eos%gamma < 60) then
                    ! (as the scene's gamma: the density diffusion's power)
                    write (buf, '(a,i0,a,es11.3)') 'phase ', k, ': the '// &
                        'Tait exponent gamma must be below 60; got', &
                        ph%eos%gamma
                    call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf))
                    return
                end if
                ph%eos%i_gamma = nint(ph%eos%gamma)
                ph%eos%c0 = sqrt(ph%eos%gamma * ph%eos%b / ph%eos%rho0)
            end associate
        end do
        if (.not. (c%interface_k >= 0)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'interface_k must be >= 0')
            return
        end if
        if (c%backpressure < 0 .or. c%backpressure > 2) then
            write (buf, '(a,i0)') 'backpressure must be 0 (off), 1 (the '// &
                'initial water column) or 2 (the water column now); got ', &
                c%backpressure
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        if (c%backpressure == 2 .and. all(c%phases(1:c%nphase)%granular)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'backpressure 2 '// &
                           '(the water column) needs a water phase')
            return
        end if
    end subroutine finalise_phases
end module config
