!> What the pair sweep of a scene computes: its parameters, fixed when the
!> run is configured (`config_finalise`), and the codes of its options.
module sweep_plan
    use kinds, only: wp, ip
    use kernels, only: kernel_t
    use rheology, only: granular_t
    use riemann, only: riemann_t, RIEMANN_NONE
    use eos, only: eos_t
    implicit none
    private
    public :: force_params_t, plan_sweep, VISC_ARTIFICIAL, VISC_LAMINAR, &
              VISC_SPS, VISC_GRANULAR, BC_REPULSIVE, BC_DYNAMIC, &
              FP_MAX_PHASES, SWEEP_WATER, SWEEP_LAMINAR, SWEEP_SPS, &
              SWEEP_RIEMANN, SWEEP_RIEMANN_SPS, SWEEP_GRANULAR, &
              SWEEP_TWO_PHASE
    integer(ip), parameter :: FP_MAX_PHASES = 4    !< phases of a scene
    integer(ip), parameter :: VISC_ARTIFICIAL = 1  !< Monaghan (1992)
    integer(ip), parameter :: VISC_LAMINAR = 2     !< Lo & Shao (2002)
    integer(ip), parameter :: VISC_SPS = 3         !< laminar + SPS
    !> mu(I) granular fluid: per-particle apparent viscosity (`rheology`)
    integer(ip), parameter :: VISC_GRANULAR = 4
    integer(ip), parameter :: BC_REPULSIVE = 1     !< Monaghan & Kos
    integer(ip), parameter :: BC_DYNAMIC = 2       !< Dalrymple

    ! The kinds of sweep, one per kind of scene: which pair loop each
    ! pair of fluid particles goes through (`sweep_particle`).
    !> SPHysics' water: Monaghan's artificial viscosity
    integer(ip), parameter :: SWEEP_WATER = 1
    !> laminar viscosity (Lo & Shao 2002)
    integer(ip), parameter :: SWEEP_LAMINAR = 2
    !> laminar viscosity, SPS stress and velocity gradients
    integer(ip), parameter :: SWEEP_SPS = 3
    !> a Riemann solver (with its laminar viscosity)
    integer(ip), parameter :: SWEEP_RIEMANN = 4
    !> a Riemann solver, the SPS stress and velocity gradients
    integer(ip), parameter :: SWEEP_RIEMANN_SPS = 5
    !> single-phase mu(I): its loop and the viscous term (implicit or not)
    integer(ip), parameter :: SWEEP_GRANULAR = 6
    !> the multi-phase terms (model.md 3)
    integer(ip), parameter :: SWEEP_TWO_PHASE = 7

    !> What the sweep computes, fixed at initialisation.
    type :: force_params_t
        !> the kind of sweep (SWEEP_*, `plan_sweep`)
        integer(ip) :: kind = SWEEP_WATER
        type(kernel_t) :: kernel
        integer(ip) :: viscosity = VISC_ARTIFICIAL
        integer(ip) :: bc = BC_DYNAMIC
        real(wp) :: alpha = 0        !< artificial viscosity coefficient
        real(wp) :: nu = 0           !< kinematic viscosity (laminar, SPS)
        real(wp) :: eta2 = 0         !< (eta_h h)^2, keeps 1/r^2 finite
        logical :: gradients = .false.   !< velocity gradients wanted
        logical :: sps = .false.         !< SPS stress (tau of each particle)
        !> each particle's apparent viscosity eta (mu(I) and multi-phase)
        logical :: granular = .false.
        !> kernel correction (SPHysics i_kernelcorrection = 1): the Shepard
        !> sum that normalises XSPH
        logical :: kernel_sums = .false.
        ! -- multi-phase scenes (model.md 3) --
        logical :: multiphase = .false.
        real(wp) :: interface_k = 0      !< Grenier K
        logical :: owen = .true.         !< Owen viscosity, water-sediment
        !> 2: viscous terms and strain rates of wall pairs see the wall
        !> mirror the fluid velocity (no-slip, Morris et al. 1997); 1: the
        !> wall particles' own velocity (SPHysics)
        real(wp) :: wall_factor = 1
        !> delta-SPH density diffusion, delta h (0: off; `diffusion_pair`)
        real(wp) :: delta_hc = 0
        !> the diffusion in a water kind of scene, whose loops leave it to
        !> `water_diffusion_loop` (`plan_sweep`)
        logical :: water_diffusion = .false.
        real(wp) :: rho0 = 1000      !< reference density (Tait)
        real(wp) :: gamma = 7        !< Tait exponent
        !> multi-phase density diffusion (`two_phase_loop`), per
        !> phase: delta h c0, the hydrostatic density slope g rho' / c0^2
        !> (rho' the weight its own EOS carries: less the pore water's where
        !> the backpressure carries that), rho0 and gamma - 2
        real(wp) :: ph_dhc(FP_MAX_PHASES) = 0, ph_grc2(FP_MAX_PHASES) = 0, &
                    ph_rho0(FP_MAX_PHASES) = 1
        integer(ip) :: ph_gexp(FP_MAX_PHASES) = 5
        !> mu(I): the granular viscous term implicit in the velocity
        !> (`implicit_viscous_step`); the sweep then only collects its pair
        !> coefficients (`granular_pairs`)
        logical :: viscous_implicit = .false.
        !> mu(I): also div(eta grad v^T), the part of the stress divergence
        !> the laminar term leaves out (`granular_loop`), from the
        !> particles' eta grad v^T / rho^2 of the last evaluation
        logical :: granular_full = .false.
        !> single-phase mu(I) scenes: the material, for the basal friction
        !> of wall pairs (`wall_viscosity`)
        type(granular_t) :: material
        !> modified dynamic boundaries (`mdbc`): 0 off (the walls' density
        !> by continuity, Dalrymple), 1 no-slip, 2 free slip
        integer(ip) :: mdbc = 0
        !> the walls' equation of state (mDBC sets their pressure)
        type(eos_t) :: wall_eos
        ! -- repulsive boundaries (SPHysics guide 2.4.2) --
        real(wp) :: wall_visc = 0    !< visc_wall
        real(wp) :: h_swl = 1        !< still water depth
        real(wp) :: c0 = 0           !< reference sound speed
        real(wp) :: gravity = 9.81_wp
        real(wp) :: inv_beta = 0     !< 10 / coef
        !> Riemann solver of fluid-fluid pairs (`riemann`); none by default
        type(riemann_t) :: rs
        !> kernel gradient correction (SPHysics i_kernelcorrection = 2):
        !> each side of a pair takes its own corrected gradient L_i grad W
        logical :: kgc = .false.
        ! -- floating bodies (see the module doc and `floating_bodies`) --
        logical :: floating = .false.
        !> factor of the repulsive wall force: the original's vnorm_mass in
        !> a scene with floating bodies (1 SC, 0.5 BCC lattice), else 1
        real(wp) :: repulsion_scale = 1
    end type force_params_t
contains

    !> The kind of sweep of a scene and the flags that follow from its
    !> viscosity, set once its options are (`config_finalise`).
    pure subroutine plan_sweep(fp)
        type(force_params_t), intent(inout) :: fp
        fp%sps = fp%viscosity == VISC_SPS
        fp%granular = fp%viscosity == VISC_GRANULAR
        if (fp%rs%solver /= RIEMANN_NONE) then
            fp%kind = merge(SWEEP_RIEMANN_SPS, SWEEP_RIEMANN, fp%sps)
        else if (fp%multiphase) then
            fp%kind = SWEEP_TWO_PHASE
        else
            select case (fp%viscosity)
            case (VISC_LAMINAR); fp%kind = SWEEP_LAMINAR
            case (VISC_SPS); fp%kind = SWEEP_SPS
            case (VISC_GRANULAR); fp%kind = SWEEP_GRANULAR
            case default; fp%kind = SWEEP_WATER
            end select
        end if
        fp%water_diffusion = fp%delta_hc > 0 .and. (fp%kind == SWEEP_WATER &
            .or. fp%kind == SWEEP_LAMINAR .or. fp%kind == SWEEP_SPS)
    end subroutine plan_sweep
end module sweep_plan
