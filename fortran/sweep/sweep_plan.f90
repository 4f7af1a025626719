!> What the pair sweep of a scene computes: its parameters, fixed when the
!> run is configured (`config_finalise`), and the codes of its options.
module sweep_plan
    use kinds, only: wp, ip
    use kernels, only: kernel_t
    use rheology, only: granular_t
    use riemann, only: riemann_t
    implicit none
    private
    public :: force_params_t, VISC_ARTIFICIAL, VISC_LAMINAR, VISC_SPS, &
              VISC_GRANULAR, BC_REPULSIVE, BC_DYNAMIC, FP_MAX_PHASES
    integer(ip), parameter :: FP_MAX_PHASES = 4    !< phases of a scene
    integer(ip), parameter :: VISC_ARTIFICIAL = 1  !< Monaghan (1992)
    integer(ip), parameter :: VISC_LAMINAR = 2     !< Lo & Shao (2002)
    integer(ip), parameter :: VISC_SPS = 3         !< laminar + SPS
    !> mu(I) granular fluid: per-particle apparent viscosity (`rheology`)
    integer(ip), parameter :: VISC_GRANULAR = 4
    integer(ip), parameter :: BC_REPULSIVE = 1     !< Monaghan & Kos
    integer(ip), parameter :: BC_DYNAMIC = 2       !< Dalrymple

    !> What the sweep computes, fixed at initialisation.
    type :: force_params_t
        type(kernel_t) :: kernel
        integer(ip) :: viscosity = VISC_ARTIFICIAL
        integer(ip) :: bc = BC_DYNAMIC
        real(wp) :: alpha = 0        !< artificial viscosity coefficient
        real(wp) :: nu = 0           !< kinematic viscosity (laminar, SPS)
        real(wp) :: eta2 = 0         !< (0.1 h)^2, keeps 1/r^2 finite
        logical :: gradients = .false.   !< velocity gradients wanted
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
        !> delta-SPH density diffusion, delta h (0: off; `diffusion_terms`)
        real(wp) :: delta_hc = 0
        real(wp) :: rho0 = 1000      !< reference density (Tait)
        real(wp) :: gamma = 7        !< Tait exponent
        !> multi-phase density diffusion (`two_phase_pair_terms`), per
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
        !> the laminar term leaves out (`granular_pair_terms`), from the
        !> particles' eta grad v^T / rho^2 of the last evaluation
        logical :: granular_full = .false.
        !> single-phase mu(I) scenes: the material, for the basal friction
        !> of wall pairs (`wall_viscosity`)
        type(granular_t) :: material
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
end module sweep_plan
