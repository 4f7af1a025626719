!> The simulation object: everything one run owns, the particles, the
!> scheme's history, the sweep's work, the moving boundaries and the
!> clock; what the run loop (`run_loop`) advances and the API holds.
module simulation
    use, intrinsic :: iso_fortran_env, only: real64
    use kinds, only: wp, ip, i8, WP_BYTES
    use particles, only: particles_t, particles_alloc
    use config, only: config_t
    use sweep, only: rates_t, sweep_work_t, wall_t, implicit_work_bytes, &
                     sweep_scratch_bytes
    use neighbours, only: cell_grid_t
    use moving_boundaries, only: gate_t, paddle_t, wedge_t
    use boundaries, only: domain_t, lost_log_t, wall_links_t
    use floating_bodies, only: body_set_t, body_set_bytes
    implicit none
    private
    public :: simulation_t, sim_allocate, sim_memory, clock_value, NCLOCK, &
              CLOCK_NAMES

    !> The clock and counters a caller can read (`clock_value`): time, dt;
    !> the last time-step test (dt_1, dt_2, dt_new); steps taken, PART and
    !> DETPART files due, particles lost; h, c0, B; the container (zmax_ini,
    !> xmin, xmax, zmin); granular scenes: the explicit viscous limit, the
    !> largest viscosity seen, particle-evaluations at eta_max; the
    !> iterations of the last implicit viscous solve and the most of any
    !> (-1: one did not converge).
    integer, parameter :: NCLOCK = 21
    character(len=16), parameter :: CLOCK_NAMES(NCLOCK) = [character(len=16) &
        :: 'time', 'dt', 'dt_1', 'dt_2', 'dt_new', 'itime', 'ngrab', &
        'ngrab_det', 'lost', 'h', 'c0', 'B', 'zmax_ini', 'xmin_container', &
        'xmax_container', 'zmin_container', 'dt_visc', 'eta_peak', &
        'eta_capped', 'cg_iters', 'cg_iters_max']

    !> Everything one run owns.
    type :: simulation_t
        type(config_t) :: cfg
        type(particles_t) :: pt
        real(wp), allocatable :: x0(:), z0(:), u0(:), w0(:), rho_old(:), &
                                 te0(:)
        real(wp), allocatable :: xdot(:), zdot(:), udot(:), wdot(:)
        !> Verlet: the state one step back; Beeman: the rates of the last two
        !> steps (allocated only for these schemes)
        real(wp), allocatable :: um1(:), wm1(:), rhom1(:), tem1(:)
        real(wp), allocatable :: udotm1(:), wdotm1(:), rdotm1(:), udoto(:), &
                                 wdoto(:), rdoto(:)
        integer(ip) :: nstep_verlet = 0
        !> this step ends with a PART file (for the i_vort vorticity)
        logical :: output_step = .false.
        type(rates_t) :: rates
        type(sweep_work_t) :: work
        !> SPS stress over density (xx, xz, zz), SPS scenes only
        real(wp), allocatable :: tau(:, :)
        !> granular scenes only: apparent dynamic viscosity of each particle
        real(wp), allocatable :: eta(:)
        !> granular_form 2: eta grad v^T / rho^2 (xx, xz, zx, zz)
        real(wp), allocatable :: btr(:, :)
        !> single-phase granular scenes: |gamma_dot| of each particle from
        !> the last evaluation (the basal friction of wall pairs)
        real(wp), allocatable :: gam(:)
        !> implicit granular viscosity: the velocity changes of each
        !> particle's last two solves (its next first guess)
        real(wp), allocatable :: vcorr(:, :)
        !> mDBC only: from each wall particle (1..nb) to its ghost, zero
        !> for one without (`mdbc`, `set_wall_ghosts`)
        real(wp), allocatable :: ghosts(:, :)
        !> multi-phase scenes only: phase of each particle (0 boundary),
        !> per phase its rho0, sediment flag and water viscosity, and the
        !> backpressure of each particle (if on)
        integer(ip), allocatable :: phase(:)
        real(wp), allocatable :: phase_rho0(:), phase_sediment(:), &
                                 phase_nu(:), p_back(:)
        !> Riemann solvers only: particle volumes (Parshikov: m / rho at
        !> each evaluation); with TVD the gradients of the last evaluation
        real(wp), allocatable :: vol(:), slopes_lag(:, :)
        !> Vila's conservative form only: mass, momentum and total energy
        !> of each particle volume (V rho, V rho u, V rho w, V E), total
        !> energy per volume E, and the step's starting values
        real(wp), allocatable :: vmass(:), vmx(:), vmz(:), ven(:), etot(:)
        real(wp), allocatable :: vol0(:), vmass0(:), vmx0(:), vmz0(:), ven0(:)
        !> repulsive boundaries only: wall links and normals
        type(wall_links_t) :: links
        type(wall_t) :: wall
        !> a cell grid for the searches outside the sweep, each of which
        !> builds it before it searches: the density filters (the fluid) and
        !> the floating bodies (every particle, after a sweep that took its
        !> pairs from its list)
        type(cell_grid_t) :: search_grid
        type(domain_t) :: domain
        type(gate_t), allocatable :: gates(:)
        type(paddle_t), allocatable :: paddles(:)
        type(wedge_t), allocatable :: wedges(:)
        !> floating bodies (nothing allocated in a scene without them)
        type(body_set_t) :: bodies
        type(lost_log_t) :: lost
        ! -- clock and counters, as SPHysics keeps them --
        real(wp) :: time = 0, dt = 0
        real(wp) :: dt_1 = 0, dt_2 = 0, dt_new = 0   !< last time-step test
        !> granular scenes: the explicit viscous limit c_nu h^2 / nu_max
        real(wp) :: dt_visc = huge(1.0_wp)
        real(wp) :: eta_peak = 0     !< largest viscosity seen (Pa s)
        !> energy guard: datum (lowest fluid z at the start), initial
        !> mechanical energy above it
        real(wp) :: e_datum = 0, e_initial = 0
        integer(i8) :: capped = 0    !< particle-evaluations at eta_max
        !> implicit granular viscosity: iterations of the last solve and the
        !> most of any solve (-1 once a solve has not converged)
        integer(ip) :: cg_iters = 0, cg_iters_max = 0
        !> the evaluation in progress is the second of a two-stage step
        !> (predictor-corrector, symplectic, Vila's)
        logical :: half_step_eval = .false.
        !> a checkpoint's pair list to make again before the next evaluation:
        !> the positions it was made at (x then z, `remake_pair_list`)
        logical :: pair_list_restored = .false.
        real(wp), allocatable :: pair_list_at(:)
        integer(i8) :: itime = 0       !< steps taken
        integer(ip) :: ngrab = 0       !< PART files due so far
        integer(ip) :: ngrab_det = 0   !< DETPART files due so far
        real(wp) :: grab_e = 0, tdetail = 0
        integer(ip) :: nstep_dbc = 0
        integer(ip) :: resume_at = 0   !< where `advance` resumes
        logical :: initialised = .false.
    end type simulation_t

contains

    !> Allocate the state and work arrays of np particles.
    subroutine sim_allocate(sim, np, nb, nbf)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(in) :: np, nb, nbf
        call particles_alloc(sim%pt, np, nb, nbf)
        allocate (sim%x0(np), sim%z0(np), sim%u0(np), sim%w0(np), &
                  sim%rho_old(np), sim%te0(np), source=0.0_wp)
        allocate (sim%xdot(np), sim%zdot(np), sim%udot(np), sim%wdot(np), &
                  source=0.0_wp)
        allocate (sim%gates(0), sim%paddles(0), sim%wedges(0))
    end subroutine sim_allocate

    !> Bytes of the arrays this simulation has allocated (state, work,
    !> and whatever its physics asked for), by group: 1 particles and
    !> integrator, 2 rates, 3 sweep work, 4 optional physics (SPS stress,
    !> viscosities, phases, backpressure, wall normals, scheme history).
    pure function sim_memory(sim) result(bytes)
        type(simulation_t), intent(in) :: sim
        real(real64) :: bytes(4)   !< (exact in any build of the core)
        real(real64), parameter :: rb = WP_BYTES   !< bytes of a real
        bytes = 0
        associate (pt => sim%pt, r => sim%rates, w => sim%work)
            bytes(1) = nbytes(pt%x) + nbytes(pt%z) + nbytes(pt%u) &
                + nbytes(pt%w) + nbytes(pt%rho) + nbytes(pt%p) &
                + nbytes(pt%mass) + nbytes(pt%te) + nbytes(pt%cs) &
                + 4.0_real64 * size(pt%iflag) + nbytes(sim%x0) + nbytes(sim%z0) &
                + nbytes(sim%u0) + nbytes(sim%w0) + nbytes(sim%rho_old) &
                + nbytes(sim%te0) + nbytes(sim%xdot) + nbytes(sim%zdot) &
                + nbytes(sim%udot) + nbytes(sim%wdot)
            bytes(2) = nbytes(r%ax) + nbytes(r%az) + nbytes(r%ar) &
                + nbytes(r%ux) + nbytes(r%wx) + nbytes(r%ate) &
                + nbytes(r%dudx) + nbytes(r%dudz) + nbytes(r%dwdx) &
                + nbytes(r%dwdz) + nbytes(r%conc) + nbytes(r%swab) &
                + nbytes(r%vort)
            bytes(3) = nbytes(w%x) + nbytes(w%z) + nbytes(w%u) + nbytes(w%w) &
                + nbytes(w%rho) + nbytes(w%pr) + nbytes(w%p) + nbytes(w%m) &
                + nbytes(w%cs) + nbytes(w%fl) + nbytes(w%ax) + nbytes(w%az) &
                + nbytes(w%ar) + nbytes(w%ux) + nbytes(w%wx) + nbytes(w%ate) &
                + nbytes(w%txx) + nbytes(w%txz) + nbytes(w%tzz) &
                + nbytes(w%gxx) + nbytes(w%gxz) + nbytes(w%gzx) &
                + nbytes(w%gzz) + nbytes(w%eta) + nbytes(w%sw) + nbytes(w%vt) &
                + nbytes(w%ph) + nbytes(w%rref) + nbytes(w%sed) &
                + nbytes(w%nuw) + nbytes(w%conc) + nbytes(w%cw) &
                + nbytes(w%cd) + nbytes(w%irho) + nbytes(w%bxx) + nbytes(w%bxz) &
                + nbytes(w%bzx) + nbytes(w%bzz) + nbytes(w%rt) &
                + sweep_scratch_bytes(w)
            if (allocated(w%grid%cell_end)) bytes(3) = bytes(3) + 4.0_real64 &
                * (size(w%grid%cell_end) + size(w%grid%order) &
                   + size(w%grid%cell_of) + size(w%grid%pcell))
            bytes(4) = nbytes(sim%um1) + nbytes(sim%wm1) + nbytes(sim%rhom1) &
                + nbytes(sim%tem1) + nbytes(sim%udotm1) + nbytes(sim%wdotm1) &
                + nbytes(sim%rdotm1) + nbytes(sim%udoto) + nbytes(sim%wdoto) &
                + nbytes(sim%rdoto) + nbytes(sim%eta) &
                + nbytes(sim%phase_rho0) + nbytes(sim%phase_sediment) &
                + nbytes(sim%phase_nu) + nbytes(sim%p_back) &
                + nbytes(sim%wall%xn) + nbytes(sim%wall%zn) &
                + nbytes(sim%wall%xt) + nbytes(sim%wall%zt) &
                + nbytes(sim%wall%delta_back) + nbytes(sim%wall%delta_fwd) &
                + nbytes(sim%vol) + nbytes(sim%vmass) + nbytes(sim%vmx) &
                + nbytes(sim%vmz) + nbytes(sim%ven) + nbytes(sim%etot) &
                + nbytes(sim%vol0) + nbytes(sim%vmass0) + nbytes(sim%vmx0) &
                + nbytes(sim%vmz0) + nbytes(sim%ven0) + nbytes(r%av) &
                + nbytes(w%en) + nbytes(w%vol) + nbytes(w%av)
            if (allocated(sim%slopes_lag)) bytes(4) = bytes(4) + rb &
                * (size(sim%slopes_lag) + size(r%slopes))
            if (allocated(w%sl)) bytes(4) = bytes(4) + rb &
                * (size(w%sl) + size(w%gs))
            if (allocated(sim%tau)) bytes(4) = bytes(4) + rb * size(sim%tau)
            if (allocated(sim%btr)) bytes(4) = bytes(4) + rb * size(sim%btr)
            bytes(4) = bytes(4) + nbytes(sim%gam)
            bytes(3) = bytes(3) + nbytes(w%gam)
            if (allocated(sim%vcorr)) bytes(4) = bytes(4) + rb &
                * size(sim%vcorr)
            bytes(3) = bytes(3) + implicit_work_bytes(w%iv)
            if (allocated(sim%phase)) bytes(4) = bytes(4) + 4.0_real64 &
                                                 * size(sim%phase)
            bytes(4) = bytes(4) + body_set_bytes(sim%bodies)
            if (allocated(w%el)) bytes(3) = bytes(3) + nbytes(w%el)
        end associate
    contains
        pure real(real64) function nbytes(a)
            real(wp), allocatable, intent(in) :: a(:)
            nbytes = 0
            if (allocated(a)) nbytes = rb * size(a)
        end function nbytes
    end function sim_memory

    !> Clock entry `name` (one of `CLOCK_NAMES`; 0 for any other name).
    pure real(wp) function clock_value(sim, name) result(v)
        type(simulation_t), intent(in) :: sim
        character(len=*), intent(in) :: name
        select case (trim(name))
        case ('time'); v = sim%time
        case ('dt'); v = sim%dt
        case ('dt_1'); v = sim%dt_1
        case ('dt_2'); v = sim%dt_2
        case ('dt_new'); v = sim%dt_new
        case ('itime'); v = real(sim%itime, wp)
        case ('ngrab'); v = sim%ngrab
        case ('ngrab_det'); v = sim%ngrab_det
        case ('lost'); v = sim%lost%count
        case ('h'); v = sim%cfg%h
        case ('c0'); v = sim%cfg%eos%c0
        case ('B'); v = sim%cfg%b
        case ('zmax_ini'); v = sim%domain%zmax_ini
        case ('xmin_container'); v = sim%domain%xmin
        case ('xmax_container'); v = sim%domain%xmax
        case ('zmin_container'); v = sim%domain%zmin
        case ('dt_visc'); v = sim%dt_visc
        case ('eta_peak'); v = sim%eta_peak
        case ('eta_capped'); v = real(sim%capped, wp)
        case ('cg_iters'); v = sim%cg_iters
        case ('cg_iters_max'); v = sim%cg_iters_max
        case default; v = 0
        end select
    end function clock_value
end module simulation
