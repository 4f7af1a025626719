!> The time-stepping schemes of SPHysics2D.
!>
!> The schemes of SPHysics2D:
!> - predictor-corrector (i_algorithm = 1): half steps from the old state
!>   with the predicted and then the corrected rates, extrapolated to the
!>   full step (phi = 2 phi_half - phi_old); two force evaluations;
!> - Verlet (2): phi(n+1) = phi(n-1) + 2 dt dphi/dt(n), positions
!>   x + dt xdot + dt^2/2 udot, with a forward Euler step every
!>   ndt_VerletPerform steps against the odd-even decoupling; one evaluation;
!> - symplectic (3): position Verlet with the density update
!>   rho = rho_old (2 - eps dt)/(2 + eps dt), eps = -(drho/dt)/rho; two;
!> - Beeman (4): the Beeman predictor (weights 3/2, -1/2 on the rates of
!>   this and the last step) and the Adams-Moulton corrector (5, 8, -1)/12;
!>   two evaluations.  The original's Beeman never advances time (its dt is
!>   the minimum of two never-set variables, zero); here it starts from the
!>   case's dt and then takes the variable step like the others.
!> Dynamic boundaries update their density only every ndt_DBCPerform
!> steps and never below rho0 (Hughes & Graham 2009), as the original.
!>
!> With position_precision = 1 every stored position is rounded to single
!> precision, which is what the original's default build holds; the
!> arithmetic stays in double.
!>
!> The clock advances by the time step computed during the step (the one
!> the next step uses), not by the one just taken, exactly as SPHysics2D
!> does; the difference is at most one dt over a run, and keeping it makes
!> the DT and PART times match the original's.
module time_schemes
    use, intrinsic :: iso_fortran_env, only: real32
    use kinds, only: wp, ip
    use status, only: SPH_OK
    use simulation, only: simulation_t
    use config, only: config_t, pore_water_density, ALG_SYMPLECTIC, &
                      ALG_VERLET, ALG_BEEMAN, &
                      BC_DALRYMPLE, BC_REPULSIVE
    use eos, only: tait_pressure, tait_sound_speed, eos_pressure, &
                   eos_sound_speed, EOS_TAIT
    use sweep_plan, only: VISC_LAMINAR, VISC_SPS, VISC_GRANULAR
    use sweep, only: rates_alloc, compute_rates, remake_pair_list
    use implicit_viscous, only: implicit_viscous_step
    use rheology, only: granular_viscosity, strain_rate_magnitude
    use pore_pressure, only: column_pore_pressure
    use filters, only: density_filter
    use moving_boundaries, only: move_gates, move_paddle, move_wedge
    use boundaries, only: check_limits, update_normals
    use neighbours, only: grid_build
    use riemann, only: RIEMANN_NONE, RIEMANN_VILA, RIEMANN_PARSHIKOV, NSLOPE
    use floating_bodies, only: body_forces, body_time_step, move_bodies
    implicit none
    private
    public :: take_step, apply_density_filter, update_eos, sim_prepare, &
              riemann_reset, refresh_pore_pressure


contains


    !> The end-of-step moves of all boundaries that move: the prescribed
    !> ones (`move_objects`, positions stored at the run's precision), then
    !> the floating bodies over dt_move.
    subroutine move_boundaries(sim, dt_move)
        type(simulation_t), intent(inout) :: sim
        real(wp), intent(in) :: dt_move
        call move_objects(sim)
        call store_positions(sim, sim%pt%nbf + 1, sim%pt%np)
        call move_floating(sim, dt_move)
    end subroutine move_boundaries

    !> Move every object with prescribed motion to time t (the full-step
    !> move of SPHysics' movingObjects), then refresh the wall normals of
    !> the moving boundary particles.
    subroutine move_objects(sim)
        type(simulation_t), intent(inout) :: sim
        integer(ip) :: k
        if (size(sim%gates) > 0) call move_gates(sim%pt, sim%gates, sim%time, &
                                                 sim%dt, sim%domain%zmax_ini)
        do k = 1, size(sim%paddles)
            call move_paddle(sim%pt, sim%paddles(k), sim%time)
        end do
        do k = 1, size(sim%wedges)
            call move_wedge(sim%pt, sim%wedges(k), sim%time, sim%dt)
        end do
        ! (as the original, after a paddle only: a wedge or gate translates)
        if (allocated(sim%wall%xn) .and. size(sim%paddles) > 0) then
            call update_normals(sim%pt, sim%links, sim%cfg%h, sim%wall, &
                                sim%pt%nbf + 1, sim%pt%nb)
        end if
    end subroutine move_objects

    !> Move the floating bodies over dt_move (see `floating_bodies`): twice
    !> per step with dt/2 in the predictor-corrector and symplectic steps,
    !> once with dt in Verlet and Beeman.  As the original, not in the
    !> first step.  (The original's Verlet step never moves them and its
    !> Beeman step by half a step only: both use a half step dt2 that the
    !> Verlet step never sets and that Beeman's single call halves.)
    subroutine move_floating(sim, dt_move)
        type(simulation_t), intent(inout) :: sim
        real(wp), intent(in) :: dt_move
        if (.not. allocated(sim%bodies%body) .or. sim%itime == 0) return
        call move_bodies(sim%bodies, sim%pt, sim%rates, dt_move, &
                         sim%cfg%body_force_x, -sim%cfg%gravity, sim%domain, &
                         sim%links, sim%wall, sim%cfg%h)
    end subroutine move_floating


    !> Allocate what the chosen physics needs (after the options are final):
    !> the rates, the SPS stress, the wall normals.  Nothing else is.
    subroutine sim_prepare(sim)
        type(simulation_t), intent(inout) :: sim
        integer(ip) :: np, nb
        np = sim%pt%np; nb = sim%pt%nb
        call rates_alloc(sim%rates, np, sim%cfg%fp%gradients)
        if (sim%cfg%viscosity == VISC_SPS) allocate (sim%tau(3, np), &
                                                     source=0.0_wp)
        if (sim%cfg%algorithm == ALG_VERLET) then
            allocate (sim%um1(np), sim%wm1(np), sim%rhom1(np), sim%tem1(np))
            ! as the original's reader: the state "one step back" is the
            ! initial state
            sim%u0 = sim%pt%u; sim%w0 = sim%pt%w
            sim%rho_old = sim%pt%rho; sim%te0 = sim%pt%te
        else if (sim%cfg%algorithm == ALG_BEEMAN) then
            allocate (sim%udotm1(np), sim%wdotm1(np), sim%rdotm1(np), &
                      sim%udoto(np), sim%wdoto(np), sim%rdoto(np), &
                      source=0.0_wp)
        end if
        if (sim%cfg%nphase > 0) then
            allocate (sim%phase_rho0(sim%cfg%nphase), &
                      sim%phase_sediment(sim%cfg%nphase), &
                      sim%phase_nu(sim%cfg%nphase))
            sim%phase_rho0 = sim%cfg%phases(1:sim%cfg%nphase)%eos%rho0
            sim%phase_sediment = merge(1.0_wp, 0.0_wp, &
                                       sim%cfg%phases(1:sim%cfg%nphase)%granular)
            sim%phase_nu = merge(0.0_wp, sim%cfg%phases(1:sim%cfg%nphase)%nu, &
                                 sim%cfg%phases(1:sim%cfg%nphase)%granular)
        end if
        if (sim%cfg%viscosity == VISC_GRANULAR) then
            ! no strain rate yet: the material starts at rest, at eta_max
            allocate (sim%eta(np), source=0.0_wp)
            if (sim%cfg%fp%granular_full) allocate (sim%btr(4, np), &
                                                    source=0.0_wp)
            if (sim%cfg%nphase == 0) allocate (sim%gam(np), source=0.0_wp)
            if (sim%cfg%fp%viscous_implicit) allocate (sim%vcorr(4, np), &
                                                       source=0.0_wp)
            call update_granular_viscosity(sim, .false.)
        end if
        if (sim%cfg%riemann /= RIEMANN_NONE) call riemann_prepare(sim)
        if (sim%cfg%bc == BC_REPULSIVE) then
            allocate (sim%wall%xn(nb), sim%wall%zn(nb), sim%wall%xt(nb), &
                      sim%wall%zt(nb), sim%wall%delta_back(nb), &
                      sim%wall%delta_fwd(nb), source=0.0_wp)
            call update_normals(sim%pt, sim%links, sim%cfg%h, sim%wall, &
                                1_ip, nb)
        end if
    end subroutine sim_prepare

    !> The Riemann solvers' state: volumes, lagged gradients (zero: the
    !> first evaluation is first order, as the original's), and for Vila's
    !> form the conserved quantities of each particle volume.
    subroutine riemann_prepare(sim)
        type(simulation_t), intent(inout) :: sim
        integer(ip) :: np
        np = sim%pt%np
        allocate (sim%vol(np))
        if (sim%cfg%tvd == 1) allocate (sim%slopes_lag(NSLOPE, np))
        if (sim%cfg%riemann == RIEMANN_VILA) then
            allocate (sim%vmass(np), sim%vmx(np), sim%vmz(np), sim%ven(np), &
                      sim%etot(np), sim%vol0(np), sim%vmass0(np), &
                      sim%vmx0(np), sim%vmz0(np), sim%ven0(np))
        end if
        call riemann_reset(sim)
    end subroutine riemann_prepare

    !> The Riemann solvers' state from the particles' (also after the
    !> original's restart from a PART file, whose mass column is V rho in a
    !> Vila run): V = m / rho, no lagged gradients.
    subroutine riemann_reset(sim)
        type(simulation_t), intent(inout) :: sim
        if (.not. allocated(sim%vol)) return
        sim%vol = sim%pt%mass / sim%pt%rho
        if (allocated(sim%slopes_lag)) sim%slopes_lag = 0
        if (.not. allocated(sim%vmass)) return
        associate (pt => sim%pt)
            sim%vmass = pt%mass
            sim%vmx = pt%mass * pt%u
            sim%vmz = pt%mass * pt%w
            sim%etot = pt%rho * (pt%te + 0.5_wp * (pt%u**2 + pt%w**2))
            sim%ven = sim%vol * sim%etot
        end associate
    end subroutine riemann_reset

    !> Apparent viscosity of the granular particles from the strain rate of
    !> the last evaluation (or zero strain) and the current pressure, for
    !> the next evaluation (lagged as SPHysics lags the SPS stress).
    subroutine update_granular_viscosity(sim, have_gradients)
        type(simulation_t), intent(inout) :: sim
        logical, intent(in) :: have_gradients
        integer(ip) :: i, k, n_capped
        real(wp) :: g, p_eff
        ! (each particle on its own, on all threads; the capped ones counted)
        n_capped = 0
        !$omp parallel do schedule(static) private(g, k, p_eff) &
        !$omp& reduction(+:n_capped)
        do i = sim%pt%nb + 1, sim%pt%np
            g = 0
            if (have_gradients) g = strain_rate_magnitude(sim%rates%dudx(i), &
                sim%rates%dudz(i), sim%rates%dwdx(i), sim%rates%dwdz(i))
            if (.not. allocated(sim%phase)) then
                sim%gam(i) = g
                sim%eta(i) = granular_viscosity(sim%cfg%granular, g, &
                                                sim%pt%p(i))
                if (sim%eta(i) >= sim%cfg%granular%eta_max) &
                    n_capped = n_capped + 1
                cycle
            end if
            k = sim%phase(i)
            if (sim%cfg%phases(k)%granular) then
                ! the effective (intergranular) pressure: less the pore water
                p_eff = sim%pt%p(i)
                if (allocated(sim%p_back)) p_eff = p_eff - sim%p_back(i)
                sim%eta(i) = granular_viscosity(sim%cfg%phases(k)%material, g, &
                                                p_eff)
                if (sim%eta(i) >= sim%cfg%phases(k)%material%eta_max) &
                    n_capped = n_capped + 1
            else
                sim%eta(i) = sim%pt%rho(i) * sim%cfg%phases(k)%nu
            end if
        end do
        sim%capped = sim%capped + n_capped
        sim%eta_peak = max(sim%eta_peak, maxval(sim%eta))
        if (allocated(sim%btr) .and. have_gradients) then
            ! eta grad v^T / rho^2: B_ab = eta d_a v_b
            !$omp parallel do schedule(static) private(g)
            do i = sim%pt%nb + 1, sim%pt%np
                g = sim%eta(i) / sim%pt%rho(i)**2
                sim%btr(1, i) = g * sim%rates%dudx(i)
                sim%btr(2, i) = g * sim%rates%dwdx(i)
                sim%btr(3, i) = g * sim%rates%dudz(i)
                sim%btr(4, i) = g * sim%rates%dwdz(i)
            end do
        end if
    end subroutine update_granular_viscosity

    !> SPS stress of the fluid from this evaluation's velocity gradients,
    !> used by the next evaluation (as SPHysics2D's `correct` does):
    !> tau = 2 nu_t S - 2/3 nu_t div u - 2/3 C_I dp^2 |S|^2 (Smagorinsky
    !> nu_t = (0.12 dp)^2 |S|, C_I = 0.0066), held as tau / rho.
    subroutine update_sps_stress(sim)
        type(simulation_t), intent(inout) :: sim
        integer(ip) :: i
        real(wp) :: prr, nut, k_sps, blin, dp
        dp = sim%cfg%sps_dp
        associate (r => sim%rates)
            !$omp parallel do schedule(static) private(prr, nut, k_sps, blin)
            do i = sim%pt%nb + 1, sim%pt%np
                prr = 2 * (r%dudx(i)**2 + r%dwdz(i)**2) &
                      + (r%dudz(i) + r%dwdx(i))**2
                nut = (0.12_wp * dp)**2 * sqrt(prr)
                k_sps = 2.0_wp / 3 * nut * (r%dudx(i) + r%dwdz(i))
                blin = 2.0_wp / 3 * 0.0066_wp * dp * dp * prr
                sim%tau(1, i) = (2 * nut * r%dudx(i) - k_sps - blin) &
                                / sim%pt%rho(i)
                sim%tau(2, i) = nut * (r%dudz(i) + r%dwdx(i)) / sim%pt%rho(i)
                sim%tau(3, i) = (2 * nut * r%dwdz(i) - k_sps - blin) &
                                / sim%pt%rho(i)
            end do
        end associate
    end subroutine update_sps_stress

    !> Pressure and sound speed of particles lo..hi from their density.
    !> In a multi-phase scene each fluid particle takes its phase's EOS,
    !> plus its backpressure when that is on (model.md eq. 20); boundary
    !> particles take the scene's EOS.
    subroutine update_eos(sim, lo, hi)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(in) :: lo, hi
        integer(ip) :: i, k
        if (.not. allocated(sim%phase)) then
            if (sim%cfg%eos%kind == EOS_TAIT) then
                ! (one entry each: the same bits on any number of threads)
                !$omp parallel do simd schedule(static)
                do i = lo, hi
                    sim%pt%p(i) = tait_pressure(sim%cfg%eos, sim%pt%rho(i))
                    sim%pt%cs(i) = tait_sound_speed(sim%cfg%eos, sim%pt%rho(i))
                end do
            else
                sim%pt%p(lo:hi) = eos_pressure(sim%cfg%eos, sim%pt%rho(lo:hi), &
                                               sim%pt%te(lo:hi))
                sim%pt%cs(lo:hi) = eos_sound_speed(sim%cfg%eos, &
                                                   sim%pt%rho(lo:hi), &
                                                   sim%pt%p(lo:hi))
            end if
            return
        end if
        !$omp parallel do schedule(static) private(k)
        do i = lo, hi
            k = sim%phase(i)
            if (k > 0) then
                sim%pt%p(i) = tait_pressure(sim%cfg%phases(k)%eos, sim%pt%rho(i))
                sim%pt%cs(i) = tait_sound_speed(sim%cfg%phases(k)%eos, &
                                                sim%pt%rho(i))
            else
                sim%pt%p(i) = tait_pressure(sim%cfg%eos, sim%pt%rho(i))
                sim%pt%cs(i) = tait_sound_speed(sim%cfg%eos, sim%pt%rho(i))
            end if
        end do
        if (allocated(sim%p_back)) then
            !$omp parallel do schedule(static)
            do i = lo, hi
                sim%pt%p(i) = sim%pt%p(i) + sim%p_back(i)
            end do
        end if
    end subroutine update_eos

    !> backpressure = 2: the pore pressure of the sediment from the water
    !> column above it now (module pore_pressure), and its pressure with it
    !> (p = Tait + P_back: the Tait part, mu(I)'s effective pressure, is
    !> unchanged).  The column width is the lattice spacing of the
    !> particles' reference volumes m / rho0 (their mean; fixed over a run,
    !> so that a restart bins alike); the averaging radius the kernel's 2h.
    subroutine refresh_pore_pressure(sim)
        type(simulation_t), intent(inout) :: sim
        logical, allocatable :: counts(:), sediment(:)
        integer(ip) :: i, k, nb
        real(wp) :: rho_w, dx
        nb = sim%pt%nb
        allocate (counts(sim%pt%np), sediment(sim%pt%np))
        counts = .false.; sediment = .false.
        dx = 0
        do i = nb + 1, sim%pt%np
            k = sim%phase(i)
            if (k < 1) cycle
            dx = dx + sim%pt%mass(i) / sim%cfg%phases(k)%eos%rho0
            counts(i) = sim%pt%iflag(i) /= 0
            sediment(i) = counts(i) .and. sim%cfg%phases(k)%granular
        end do
        dx = sqrt(dx / max(1, sim%pt%np - nb))
        rho_w = pore_water_density(sim%cfg)
        call column_pore_pressure(sim%pt%x, sim%pt%z, sim%pt%mass / sim%pt%rho, &
                                  counts, sediment, dx, 2 * sim%cfg%h, rho_w, &
                                  sim%cfg%gravity, sim%p_back)
        ! the pressure anew from the density (not p + the change of P_back,
        ! whose round-off a restart, which starts from the density, would
        ! not repeat)
        call update_eos(sim, nb + 1, sim%pt%np)
    end subroutine refresh_pore_pressure

    !> Rates at the current state: the pair sweep, then gravity and XSPH.
    subroutine evaluate(sim, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: i
        real(wp) :: g, w_sum
        logical :: want_vort
        want_vort = sim%output_step .and. sim%cfg%vorticity == 1
        stat = SPH_OK
        if (allocated(sim%pair_list_at)) then
            ! the pair list of the run that wrote the checkpoint, with the
            ! particles it had (before any is found outside below)
            if (sim%pair_list_restored) call remake_pair_list(sim%pt, &
                sim%cfg%fp, sim%work, sim%pair_list_at, stat, errmsg)
            sim%pair_list_restored = .false.
            deallocate (sim%pair_list_at)
            if (stat /= SPH_OK) return
        end if
        call check_limits(sim%pt, sim%domain, sim%time, sim%x0, sim%z0, &
                          sim%u0, sim%w0, sim%lost)
        if (sim%cfg%backpressure == 2) call refresh_pore_pressure(sim)
        if (sim%cfg%riemann == RIEMANN_PARSHIKOV) then
            sim%vol = sim%pt%mass / sim%pt%rho
        else if (sim%cfg%riemann == RIEMANN_VILA) then
            ! a particle just found outside the domain stops (check_limits)
            where (sim%pt%iflag == 0)
                sim%vmx = 0; sim%vmz = 0; sim%vmx0 = 0; sim%vmz0 = 0
            end where
        end if
        ! arrays a scene does not use are unallocated, and an unallocated
        ! actual argument is an absent optional one (Fortran 2008)
        if (sim%cfg%riemann == RIEMANN_VILA) then
            call compute_rates(sim%pt, sim%cfg%fp, sim%work, sim%rates, stat, &
                               errmsg, wall=sim%wall, vorticity=want_vort, &
                               vol=sim%vol, energy=sim%etot, &
                               slopes=sim%slopes_lag)
        else
            call compute_rates(sim%pt, sim%cfg%fp, sim%work, sim%rates, stat, &
                               errmsg, tau=sim%tau, wall=sim%wall, eta=sim%eta, &
                               phase=sim%phase, rho_ref=sim%phase_rho0, &
                               sediment=sim%phase_sediment, &
                               nu_water=sim%phase_nu, vorticity=want_vort, &
                               vol=sim%vol, energy=sim%pt%te, &
                               slopes=sim%slopes_lag, btr=sim%btr, &
                               gam=sim%gam, ghosts=sim%ghosts)
        end if
        if (stat /= SPH_OK) return
        if (allocated(sim%ghosts)) call take_wall_densities(sim)
        if (allocated(sim%bodies%body)) then
            if (sim%work%grid_stale) then
                ! the sweep's pairs came from its list: the bodies' search
                ! needs a grid of the present positions
                call grid_build(sim%search_grid, sim%pt%x, sim%pt%z, &
                                sim%pt%iflag, 2 * sim%cfg%fp%kernel%h, stat, &
                                errmsg)
                if (stat /= SPH_OK) return
                call body_forces(sim%bodies, sim%pt, sim%cfg%fp, &
                                 sim%search_grid, sim%rates, sim%wall, &
                                 sim%links, sim%cfg%h_swl)
            else
                call body_forces(sim%bodies, sim%pt, sim%cfg%fp, &
                                 sim%work%grid, sim%rates, sim%wall, &
                                 sim%links, sim%cfg%h_swl)
            end if
        end if
        if (allocated(sim%slopes_lag)) sim%slopes_lag = sim%rates%slopes
        if (sim%cfg%riemann == RIEMANN_VILA) then
            call vila_correct(sim)
            return
        end if
        if (allocated(sim%tau)) call update_sps_stress(sim)
        ! (with the implicit viscosity only the evaluation at the start of a
        ! step sets eta: the half-step velocities have not yet felt it)
        if (allocated(sim%eta) .and. .not. (sim%half_step_eval .and. &
                                            sim%cfg%fp%viscous_implicit)) &
            call update_granular_viscosity(sim, .true.)
        g = sim%cfg%gravity
        !$omp parallel do simd schedule(static)
        do i = sim%pt%nb + 1, sim%pt%np
            sim%udot(i) = sim%rates%ax(i) + sim%cfg%body_force_x * sim%pt%iflag(i)
            sim%wdot(i) = sim%rates%az(i) - g * sim%pt%iflag(i)
            sim%xdot(i) = sim%pt%u(i) + sim%cfg%eps_xsph * sim%rates%ux(i)
            sim%zdot(i) = sim%pt%w(i) + sim%cfg%eps_xsph * sim%rates%wx(i)
        end do
        if (sim%cfg%kernel_correction == 1) then
            ! kernel correction: XSPH over the Shepard sum (self included),
            ! unless that sum is below 0.1 (SPHysics' ac_KC)
            !$omp parallel do simd schedule(static) private(w_sum)
            do i = sim%pt%nb + 1, sim%pt%np
                w_sum = sim%rates%swab(i) + sim%cfg%ker%w0 * sim%pt%mass(i) &
                        / sim%pt%rho(i)
                if (.not. w_sum < 0.1_wp) then
                    sim%xdot(i) = sim%pt%u(i) + sim%cfg%eps_xsph &
                                  * sim%rates%ux(i) / w_sum
                    sim%zdot(i) = sim%pt%w(i) + sim%cfg%eps_xsph &
                                  * sim%rates%wx(i) / w_sum
                end if
            end do
        end if
    end subroutine evaluate

    !> mDBC: the wall particles that have a ghost keep the density the
    !> sweep gave them (not integrated: their rates are zeroed).
    subroutine take_wall_densities(sim)
        type(simulation_t), intent(inout) :: sim
        integer(ip) :: i, nw
        nw = size(sim%ghosts, 2)
        do i = 1, nw
            if (sim%ghosts(1, i) == 0 .and. sim%ghosts(2, i) == 0) cycle
            if (sim%pt%iflag(i) == 0) cycle
            sim%pt%rho(i) = sim%rates%rho_wall(i)
            sim%rates%ar(i) = 0
            sim%rates%ate(i) = 0
        end do
        call update_eos(sim, 1_ip, nw)
    end subroutine take_wall_densities

    !> SPHysics' variable time step from the last evaluation.
    !>
    !> dt_1 = sqrt(h / |a + g|) for the fluid particle of largest
    !> interaction acceleration, dt_2 = h / (c_max + h max(v.r/(r^2+eta^2))),
    !> dt_new = CFL min(dt_1, dt_2).
    subroutine time_step_test(sim)
        type(simulation_t), intent(inout) :: sim
        integer(ip) :: i, i_fa, i_t
        real(wp) :: fa, fa_max, cs_max, g, h, fa_t
        g = sim%cfg%gravity
        h = sim%cfg%h
        fa_max = -1
        cs_max = -1
        i_fa = 0
        ! On threads: each thread's last particle of the largest |a| in its
        ! block, then of those the largest, the later on a tie: the
        ! particle a serial pass finds (the last of the largest).
        !$omp parallel default(shared) private(i, fa, fa_t, i_t) &
        !$omp& reduction(max:cs_max)
        fa_t = -1
        i_t = 0
        !$omp do schedule(static)
        do i = sim%pt%nb + 1, sim%pt%np
            fa = sqrt(sim%rates%ax(i)**2 + sim%rates%az(i)**2)
            if (fa >= fa_t) then
                i_t = i
                fa_t = fa
            end if
            cs_max = max(cs_max, sim%pt%cs(i))
        end do
        !$omp end do
        !$omp critical (time_step_largest_force)
        if (i_t > 0) then
            if (fa_t > fa_max .or. (fa_t == fa_max .and. i_t > i_fa)) then
                i_fa = i_t
                fa_max = fa_t
            end if
        end if
        !$omp end critical (time_step_largest_force)
        !$omp end parallel
        if (allocated(sim%bodies%body)) call body_time_step(sim%bodies, &
            sim%pt, sim%rates, i_fa, fa_max, cs_max)
        if (i_fa > 0) then
            sim%dt_1 = sqrt(h) / ((sim%rates%ax(i_fa) + sim%cfg%body_force_x)**2 &
                                  + (sim%rates%az(i_fa) - g)**2)**0.25_wp
        else
            sim%dt_1 = sqrt(h) / (sim%cfg%body_force_x**2 + g**2)**0.25_wp
        end if
        if (cs_max > 0) then
            sim%dt_2 = h / (cs_max + h * sim%rates%visc_dt)
        else
            sim%dt_2 = sim%dt_1
        end if
        sim%dt_new = sim%cfg%cfl * min(sim%dt_1, sim%dt_2)
        if (allocated(sim%eta)) then
            ! explicit viscous limit (model.md 1): the paper does not state it,
            ! a large apparent viscosity makes it the binding one
            sim%dt_visc = sim%cfg%c_nu * h * h &
                          / maxval(sim%eta(sim%pt%nb + 1:) &
                                   / sim%pt%rho(sim%pt%nb + 1:))
            ! (reported, but not binding when the viscosity is implicit)
            if (.not. sim%cfg%fp%viscous_implicit) &
                sim%dt_new = min(sim%dt_new, sim%dt_visc)
        else
            call laminar_time_limit(sim)
        end if
    end subroutine time_step_test

    !> The explicit viscous limit dt <= c_nu h^2 / nu of a Newtonian water
    !> scene (laminar or SPS viscosity; Morris et al. 1997).  SPHysics
    !> applies none: at water's nu it is seconds and never binds, but a
    !> viscous fluid at a fine spacing otherwise steps past it and its
    !> laminar term grows unstable.
    pure subroutine laminar_time_limit(sim)
        type(simulation_t), intent(inout) :: sim
        if (sim%cfg%viscosity /= VISC_LAMINAR &
            .and. sim%cfg%viscosity /= VISC_SPS) return
        if (.not. (sim%cfg%nu > 0 .and. sim%cfg%c_nu > 0)) return
        sim%dt_visc = sim%cfg%c_nu * sim%cfg%h**2 / sim%cfg%nu
        sim%dt_new = min(sim%dt_new, sim%dt_visc)
    end subroutine laminar_time_limit

    !> Round the positions of particles lo..hi to single precision when the
    !> run holds them so (see module doc).
    subroutine store_positions(sim, lo, hi)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(in) :: lo, hi
        integer(ip) :: i
        if (sim%cfg%position_precision /= 1) return
        !$omp parallel do simd schedule(static)
        do i = lo, hi
            sim%pt%x(i) = real(real(sim%pt%x(i), real32), wp)
            sim%pt%z(i) = real(real(sim%pt%z(i), real32), wp)
        end do
    end subroutine store_positions

    !> Half-step density (and thermal energy) of boundary particles.
    pure subroutine dbc_half_step(sim, dt2)
        type(simulation_t), intent(inout) :: sim
        real(wp), intent(in) :: dt2
        integer(ip) :: nb
        nb = sim%pt%nb
        sim%pt%rho(1:nb) = max(sim%rho_old(1:nb) + dt2 * sim%rates%ar(1:nb), &
                               sim%cfg%rho0)
        sim%pt%te(1:nb) = sim%te0(1:nb) + dt2 * sim%rates%ate(1:nb)
    end subroutine dbc_half_step

    !> Vila's form after the sweep (SPHysics2D's conservative `correct`):
    !> rates per volume times the volume, plus gravity (and the body force)
    !> on the momentum; rates%ax, az become d(V rho u)/dt, d(V rho w)/dt,
    !> ar d(V rho)/dt, av dV/dt, ate d(V E)/dt.  XSPH as usual.
    pure subroutine vila_correct(sim)
        type(simulation_t), intent(inout) :: sim
        integer(ip) :: i
        associate (r => sim%rates, pt => sim%pt)
            do i = pt%nb + 1, pt%np
                r%av(i) = sim%vol(i) * r%av(i)
                r%ar(i) = sim%vol(i) * r%ar(i)
                r%ax(i) = sim%vol(i) * r%ax(i) &
                          + sim%vmass(i) * sim%cfg%body_force_x * pt%iflag(i)
                r%az(i) = sim%vol(i) * r%az(i) &
                          - sim%vmass(i) * sim%cfg%gravity * pt%iflag(i)
                r%ate(i) = sim%vol(i) * r%ate(i)
                sim%xdot(i) = pt%u(i) + sim%cfg%eps_xsph * r%ux(i)
                sim%zdot(i) = pt%w(i) + sim%cfg%eps_xsph * r%wx(i)
            end do
        end associate
    end subroutine vila_correct

    !> The variable time step of Vila's form: as `time_step_test`, with
    !> the particle of largest interaction force (momentum rate less its
    !> weight) and dt_1 = sqrt(h) / sqrt(|F| / (V rho)).
    subroutine vila_time_step(sim)
        type(simulation_t), intent(inout) :: sim
        integer(ip) :: i, i_fa
        real(wp) :: fa, fa_max, cs_max, h
        h = sim%cfg%h
        fa_max = -1; cs_max = -1; i_fa = 0
        associate (r => sim%rates)
            do i = sim%pt%nb + 1, sim%pt%np
                fa = sqrt((r%ax(i) - sim%vmass(i) * sim%cfg%body_force_x)**2 &
                          + (r%az(i) + sim%vmass(i) * sim%cfg%gravity)**2)
                if (fa >= fa_max) then
                    i_fa = i
                    fa_max = fa
                end if
                cs_max = max(cs_max, sim%pt%cs(i))
            end do
            ! floating bodies: their particles by force too (body forces
            ! are forces here), with their speeds among the signal speeds
            if (allocated(sim%bodies%body)) then
                do i = sim%bodies%lo, sim%bodies%hi
                    fa = sqrt(r%ax(i)**2 + r%az(i)**2)
                    if (fa >= fa_max) then
                        i_fa = i
                        fa_max = fa
                    end if
                    cs_max = max(cs_max, sim%pt%cs(i), &
                                 sqrt(sim%pt%u(i)**2 + sim%pt%w(i)**2))
                end do
                if (.not. abs(fa_max) > 0) i_fa = 0
            end if
            if (i_fa > 0) then
                sim%dt_1 = sqrt(h) / ((r%ax(i_fa)**2 + r%az(i_fa)**2)**0.25_wp &
                                      / sqrt(sim%vmass(i_fa)))
            else
                sim%dt_1 = sqrt(h) / (sim%cfg%body_force_x**2 &
                                      + sim%cfg%gravity**2)**0.25_wp
            end if
        end associate
        if (cs_max > 0) then
            sim%dt_2 = h / (cs_max + h * sim%rates%visc_dt)
        else
            sim%dt_2 = sim%dt_1
        end if
        sim%dt_new = sim%cfg%cfl * min(sim%dt_1, sim%dt_2)
        call laminar_time_limit(sim)
    end subroutine vila_time_step

    !> Primitive variables of fluid particles from the conserved ones:
    !> rho = V rho / V, u = V rho u / V rho, E = V E / V, the specific
    !> internal energy e = E / rho - |u|^2 / 2, then the EOS.
    subroutine vila_primitives(sim)
        type(simulation_t), intent(inout) :: sim
        integer(ip) :: nb1, np
        nb1 = sim%pt%nb + 1; np = sim%pt%np
        associate (pt => sim%pt)
            pt%rho(nb1:np) = sim%vmass(nb1:np) / sim%vol(nb1:np)
            pt%u(nb1:np) = sim%vmx(nb1:np) / sim%vmass(nb1:np)
            pt%w(nb1:np) = sim%vmz(nb1:np) / sim%vmass(nb1:np)
            sim%etot(nb1:np) = sim%ven(nb1:np) / sim%vol(nb1:np)
            pt%te(nb1:np) = sim%etot(nb1:np) / pt%rho(nb1:np) &
                            - 0.5_wp * (pt%u(nb1:np)**2 + pt%w(nb1:np)**2)
        end associate
        call update_eos(sim, nb1, np)
    end subroutine vila_primitives

    !> A step of Vila's conservative form (predictor-corrector or
    !> symplectic, SPHysics2D's *_Conservative steps): the conserved
    !> quantities of each particle volume advance, then the primitives
    !> follow.  The symplectic corrector takes the volume and mass with the
    !> implicit-in-rate update phi_old (2 + eps dt)/(2 - eps dt) of the
    !> original (eps = dV/dt / V; for the mass, eps = 2 ar / (2 V rho)) and
    !> the energy from the half step.
    subroutine vila_step(sim, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: nb1, np
        real(wp) :: dt, dt2, ddt_p
        np = sim%pt%np; nb1 = sim%pt%nb + 1
        dt = sim%dt; dt2 = 0.5_wp * dt
        sim%rates%visc_dt = 0
        ddt_p = dt
        call evaluate(sim, stat, errmsg)
        if (stat /= SPH_OK) return
        if (sim%cfg%variable_dt == 1) then
            call vila_time_step(sim)
            ddt_p = sim%dt_new
        end if
        sim%x0 = sim%pt%x; sim%z0 = sim%pt%z
        sim%u0 = sim%pt%u; sim%w0 = sim%pt%w
        sim%vol0 = sim%vol; sim%vmass0 = sim%vmass
        sim%vmx0 = sim%vmx; sim%vmz0 = sim%vmz; sim%ven0 = sim%ven
        call half_step()
        call vila_primitives(sim)
        call store_positions(sim, nb1, np)
        call move_floating(sim, dt2)
        sim%half_step_eval = .true.
        call evaluate(sim, stat, errmsg)
        sim%half_step_eval = .false.
        if (stat /= SPH_OK) return
        associate (r => sim%rates, pt => sim%pt)
            if (sim%cfg%algorithm == ALG_SYMPLECTIC) then
                sim%vol(nb1:np) = sim%vol0(nb1:np) &
                    * (2 + r%av(nb1:np) / sim%vol(nb1:np) * dt) &
                    / (2 - r%av(nb1:np) / sim%vol(nb1:np) * dt)
                sim%vmass(nb1:np) = sim%vmass0(nb1:np) &
                    * (2 * sim%vmass(nb1:np) + r%ar(nb1:np) * dt) &
                    / (2 * sim%vmass(nb1:np) - r%ar(nb1:np) * dt)
                sim%vmx(nb1:np) = sim%vmx0(nb1:np) + dt * r%ax(nb1:np)
                sim%vmz(nb1:np) = sim%vmz0(nb1:np) + dt * r%az(nb1:np)
                sim%ven(nb1:np) = sim%ven(nb1:np) + dt2 * r%ate(nb1:np)
                call vila_primitives(sim)
                pt%x(nb1:np) = sim%x0(nb1:np) + dt2 * (sim%u0(nb1:np) &
                                                       + pt%u(nb1:np))
                pt%z(nb1:np) = sim%z0(nb1:np) + dt2 * (sim%w0(nb1:np) &
                                                       + pt%w(nb1:np))
                call move_boundaries(sim, dt2)
                if (sim%cfg%variable_dt == 1) then
                    call vila_time_step(sim)
                    sim%dt = min(ddt_p, sim%dt_new)
                end if
            else
                if (sim%cfg%variable_dt == 1) then
                    call vila_time_step(sim)
                    sim%dt = min(ddt_p, sim%dt_new)
                end if
                call half_step()
                sim%vol(nb1:np) = 2 * sim%vol(nb1:np) - sim%vol0(nb1:np)
                sim%vmass(nb1:np) = 2 * sim%vmass(nb1:np) - sim%vmass0(nb1:np)
                sim%vmx(nb1:np) = 2 * sim%vmx(nb1:np) - sim%vmx0(nb1:np)
                sim%vmz(nb1:np) = 2 * sim%vmz(nb1:np) - sim%vmz0(nb1:np)
                sim%ven(nb1:np) = 2 * sim%ven(nb1:np) - sim%ven0(nb1:np)
                pt%x(nb1:np) = 2 * pt%x(nb1:np) - sim%x0(nb1:np)
                pt%z(nb1:np) = 2 * pt%z(nb1:np) - sim%z0(nb1:np)
                call vila_primitives(sim)
                call move_boundaries(sim, dt2)
            end if
        end associate
        sim%itime = sim%itime + 1
        sim%time = sim%time + sim%dt
    contains
        !> Half a step from the step's start with the latest rates.
        subroutine half_step()
            associate (r => sim%rates, pt => sim%pt)
                sim%vol(nb1:np) = sim%vol0(nb1:np) + dt2 * r%av(nb1:np)
                sim%vmass(nb1:np) = sim%vmass0(nb1:np) + dt2 * r%ar(nb1:np)
                sim%vmx(nb1:np) = sim%vmx0(nb1:np) + dt2 * r%ax(nb1:np)
                sim%vmz(nb1:np) = sim%vmz0(nb1:np) + dt2 * r%az(nb1:np)
                sim%ven(nb1:np) = sim%ven0(nb1:np) + dt2 * r%ate(nb1:np)
                pt%x(nb1:np) = sim%x0(nb1:np) + dt2 * sim%xdot(nb1:np)
                pt%z(nb1:np) = sim%z0(nb1:np) + dt2 * sim%zdot(nb1:np)
            end associate
        end subroutine half_step
    end subroutine vila_step

    !> The predictor-corrector's predictor: the state at the start of the
    !> step kept (x0 .. te0), the fluid moved half a step with the rates of
    !> the first evaluation.
    subroutine predictor_half_step(sim, dt2)
        type(simulation_t), intent(inout) :: sim
        real(wp), intent(in) :: dt2
        integer(ip) :: nb, np
        nb = sim%pt%nb; np = sim%pt%np
        associate (pt => sim%pt, r => sim%rates)
            call keep_state(np, pt%x, pt%z, pt%u, pt%w, pt%rho, pt%te, &
                            sim%x0, sim%z0, sim%u0, sim%w0, sim%rho_old, sim%te0)
            call advance(np - nb, dt2, r%ar(nb + 1:), r%ate(nb + 1:), &
                sim%xdot(nb + 1:), sim%zdot(nb + 1:), sim%udot(nb + 1:), &
                sim%wdot(nb + 1:), sim%x0(nb + 1:), sim%z0(nb + 1:), &
                sim%u0(nb + 1:), sim%w0(nb + 1:), sim%rho_old(nb + 1:), &
                sim%te0(nb + 1:), pt%x(nb + 1:), pt%z(nb + 1:), pt%u(nb + 1:), &
                pt%w(nb + 1:), pt%rho(nb + 1:), pt%te(nb + 1:))
        end associate
        call store_positions(sim, nb + 1, np)
    end subroutine predictor_half_step

    ! The passes of the predictor-corrector over the particles, on all
    ! threads (each entry on its own: the same bits on any number of
    ! threads).  Explicit-shape arrays tell the compiler that none overlaps
    ! another, so that the loops vectorise.

    !> phi0 = phi for n particles.
    subroutine keep_state(n, x, z, u, w, rho, te, x0, z0, u0, w0, rho0, te0)
        integer(ip), intent(in) :: n
        real(wp), intent(in) :: x(n), z(n), u(n), w(n), rho(n), te(n)
        real(wp), intent(out) :: x0(n), z0(n), u0(n), w0(n), rho0(n), te0(n)
        integer(ip) :: i
        !$omp parallel do simd schedule(static)
        do i = 1, n
            x0(i) = x(i); z0(i) = z(i); u0(i) = u(i); w0(i) = w(i)
            rho0(i) = rho(i); te0(i) = te(i)
        end do
    end subroutine keep_state

    !> phi = phi0 + dt2 dphi/dt, for n particles.
    subroutine advance(n, dt2, ar, ate, xdot, zdot, udot, wdot, x0, z0, u0, &
                       w0, rho0, te0, x, z, u, w, rho, te)
        integer(ip), intent(in) :: n
        real(wp), intent(in) :: dt2
        real(wp), intent(in) :: ar(n), ate(n), xdot(n), zdot(n), udot(n), &
                                wdot(n), x0(n), z0(n), u0(n), w0(n), rho0(n), &
                                te0(n)
        real(wp), intent(out) :: x(n), z(n), u(n), w(n), rho(n), te(n)
        integer(ip) :: i
        !$omp parallel do simd schedule(static)
        do i = 1, n
            x(i) = x0(i) + dt2 * xdot(i)
            z(i) = z0(i) + dt2 * zdot(i)
            u(i) = u0(i) + dt2 * udot(i)
            w(i) = w0(i) + dt2 * wdot(i)
            rho(i) = rho0(i) + dt2 * ar(i)
            te(i) = te0(i) + dt2 * ate(i)
        end do
    end subroutine advance

    !> phi = 2 phi - phi0, for n particles: the step extrapolated from the
    !> half step.
    subroutine extrapolate(n, x0, z0, u0, w0, rho0, te0, x, z, u, w, rho, te)
        integer(ip), intent(in) :: n
        real(wp), intent(in) :: x0(n), z0(n), u0(n), w0(n), rho0(n), te0(n)
        real(wp), intent(inout) :: x(n), z(n), u(n), w(n), rho(n), te(n)
        integer(ip) :: i
        !$omp parallel do simd schedule(static)
        do i = 1, n
            x(i) = 2 * x(i) - x0(i)
            z(i) = 2 * z(i) - z0(i)
            u(i) = 2 * u(i) - u0(i)
            w(i) = 2 * w(i) - w0(i)
            rho(i) = 2 * rho(i) - rho0(i)
            te(i) = 2 * te(i) - te0(i)
        end do
    end subroutine extrapolate

    !> One step of the chosen scheme; time and itime are advanced.
    subroutine take_step(sim, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: nb1, np, nb
        real(wp) :: dt, dt2, ddt_p
        logical :: dbc_now
        if (sim%cfg%riemann == RIEMANN_VILA) then
            call vila_step(sim, stat, errmsg)
            return
        else if (sim%cfg%algorithm == ALG_VERLET) then
            call verlet_step(sim, stat, errmsg)
            return
        else if (sim%cfg%algorithm == ALG_BEEMAN) then
            call beeman_step(sim, stat, errmsg)
            return
        end if
        np = sim%pt%np
        nb = sim%pt%nb
        nb1 = nb + 1
        dt = sim%dt
        dt2 = 0.5_wp * dt
        sim%rates%visc_dt = 0
        ddt_p = dt
        ! ---- first evaluation, at the start of the step ----
        call evaluate(sim, stat, errmsg)
        if (stat /= SPH_OK) return
        if (sim%cfg%variable_dt == 1) then
            call time_step_test(sim)
            ddt_p = sim%dt_new
        end if
        call predictor_half_step(sim, dt2)
        call update_eos(sim, nb1, np)
        dbc_now = .false.
        if (sim%cfg%bc == BC_DALRYMPLE) then
            sim%nstep_dbc = sim%nstep_dbc + 1
            if (mod(sim%nstep_dbc, sim%cfg%ndt_dbc) == 0) then
                call dbc_half_step(sim, dt2)
                call update_eos(sim, 1_ip, nb)
                dbc_now = .true.
                sim%nstep_dbc = 0
            end if
        end if
        call move_floating(sim, dt2)
        ! ---- second evaluation, at the half step ----
        sim%half_step_eval = .true.
        call evaluate(sim, stat, errmsg)
        sim%half_step_eval = .false.
        if (stat /= SPH_OK) return
        if (sim%cfg%algorithm == ALG_SYMPLECTIC) then
            call symplectic_finish(sim, dt, dt2, dbc_now)
            call move_boundaries(sim, dt2)
            if (sim%cfg%variable_dt == 1) then
                call time_step_test(sim)
                sim%dt = min(ddt_p, sim%dt_new)
            end if
        else
            if (sim%cfg%variable_dt == 1) then
                call time_step_test(sim)
                sim%dt = min(ddt_p, sim%dt_new)
            end if
            call corrector_finish(sim, dt2, dbc_now)
            call move_boundaries(sim, dt2)
        end if
        sim%itime = sim%itime + 1
        sim%time = sim%time + sim%dt
    end subroutine take_step

    !> First particle whose density the scheme integrates: all with dynamic
    !> boundaries, the fluid with repulsive ones (the original's nstart).
    pure integer(ip) function first_evolving(sim) result(i0)
        type(simulation_t), intent(in) :: sim
        i0 = merge(1_ip, sim%pt%nb + 1, sim%cfg%bc == BC_DALRYMPLE)
    end function first_evolving

    !> A Verlet step (one force evaluation).  With dynamic boundaries the
    !> boundary density is integrated every step, without the
    !> ndt_DBCPerform correction or the rho0 floor, as in the original.
    subroutine verlet_step(sim, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: nb1, np, i0
        real(wp) :: dt
        logical :: euler
        np = sim%pt%np; nb1 = sim%pt%nb + 1
        i0 = first_evolving(sim)
        sim%rates%visc_dt = 0
        call evaluate(sim, stat, errmsg)
        if (stat /= SPH_OK) return
        if (sim%cfg%variable_dt == 1) then
            call time_step_test(sim)
            sim%dt = sim%dt_new
        end if
        dt = sim%dt
        ! shift the history: m1 <- old <- now
        sim%um1(i0:np) = sim%u0(i0:np); sim%wm1(i0:np) = sim%w0(i0:np)
        sim%rhom1(i0:np) = sim%rho_old(i0:np); sim%tem1(i0:np) = sim%te0(i0:np)
        sim%x0(i0:np) = sim%pt%x(i0:np); sim%z0(i0:np) = sim%pt%z(i0:np)
        sim%u0(i0:np) = sim%pt%u(i0:np); sim%w0(i0:np) = sim%pt%w(i0:np)
        sim%rho_old(i0:np) = sim%pt%rho(i0:np); sim%te0(i0:np) = sim%pt%te(i0:np)
        sim%nstep_verlet = sim%nstep_verlet + 1
        euler = mod(sim%nstep_verlet, sim%cfg%ndt_verlet) == 0
        if (euler) sim%nstep_verlet = 0
        associate (pt => sim%pt)
            pt%x(nb1:np) = sim%x0(nb1:np) + sim%xdot(nb1:np) * dt &
                           + sim%udot(nb1:np) * 0.5_wp * dt * dt
            pt%z(nb1:np) = sim%z0(nb1:np) + sim%zdot(nb1:np) * dt &
                           + sim%wdot(nb1:np) * 0.5_wp * dt * dt
            if (euler) then
                pt%u(nb1:np) = sim%u0(nb1:np) + dt * sim%udot(nb1:np)
                pt%w(nb1:np) = sim%w0(nb1:np) + dt * sim%wdot(nb1:np)
                pt%rho(i0:np) = sim%rho_old(i0:np) + dt * sim%rates%ar(i0:np)
                pt%te(i0:np) = sim%te0(i0:np) + dt * sim%rates%ate(i0:np)
            else
                pt%u(nb1:np) = sim%um1(nb1:np) + 2 * dt * sim%udot(nb1:np)
                pt%w(nb1:np) = sim%wm1(nb1:np) + 2 * dt * sim%wdot(nb1:np)
                pt%rho(i0:np) = sim%rhom1(i0:np) + 2 * dt * sim%rates%ar(i0:np)
                pt%te(i0:np) = sim%tem1(i0:np) + 2 * dt * sim%rates%ate(i0:np)
            end if
        end associate
        call update_eos(sim, i0, np)
        call store_positions(sim, nb1, np)
        call move_boundaries(sim, dt)
        sim%itime = sim%itime + 1
        sim%time = sim%time + sim%dt
    end subroutine verlet_step

    !> A Beeman predictor-corrector step (two force evaluations).
    subroutine beeman_step(sim, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: nb1, np, nb
        real(wp) :: dt, dt2, dsq, ddt_p
        logical :: dbc_now
        np = sim%pt%np; nb = sim%pt%nb; nb1 = nb + 1
        dt = sim%dt; dt2 = 0.5_wp * dt; dsq = dt * dt
        sim%rates%visc_dt = 0
        ddt_p = dt
        sim%udotm1 = sim%udoto; sim%wdotm1 = sim%wdoto; sim%rdotm1 = sim%rdoto
        sim%x0 = sim%pt%x; sim%z0 = sim%pt%z
        sim%u0 = sim%pt%u; sim%w0 = sim%pt%w
        sim%rho_old = sim%pt%rho; sim%te0 = sim%pt%te
        call evaluate(sim, stat, errmsg)
        if (stat /= SPH_OK) return
        if (sim%cfg%variable_dt == 1) then
            call time_step_test(sim)
            ddt_p = sim%dt_new
        end if
        associate (pt => sim%pt)
            pt%x(nb1:np) = sim%x0(nb1:np) + sim%xdot(nb1:np) * dt &
                + 2 * sim%udot(nb1:np) * dsq / 3 - sim%udotm1(nb1:np) * dsq / 6
            pt%z(nb1:np) = sim%z0(nb1:np) + sim%zdot(nb1:np) * dt &
                + 2 * sim%wdot(nb1:np) * dsq / 3 - sim%wdotm1(nb1:np) * dsq / 6
            pt%u(nb1:np) = sim%u0(nb1:np) + 1.5_wp * sim%udot(nb1:np) * dt &
                - 0.5_wp * sim%udotm1(nb1:np) * dt
            pt%w(nb1:np) = sim%w0(nb1:np) + 1.5_wp * sim%wdot(nb1:np) * dt &
                - 0.5_wp * sim%wdotm1(nb1:np) * dt
            sim%udoto(nb1:np) = sim%udot(nb1:np)
            sim%wdoto(nb1:np) = sim%wdot(nb1:np)
            pt%rho(nb1:np) = sim%rho_old(nb1:np) + 1.5_wp * sim%rates%ar(nb1:np) &
                * dt - 0.5_wp * sim%rdotm1(nb1:np) * dt
            pt%te(nb1:np) = sim%te0(nb1:np) + dt2 * sim%rates%ate(nb1:np)
            sim%rdoto(nb1:np) = sim%rates%ar(nb1:np)
            call update_eos(sim, nb1, np)
            dbc_now = .false.
            if (sim%cfg%bc == BC_DALRYMPLE) then
                sim%nstep_dbc = sim%nstep_dbc + 1
                if (mod(sim%nstep_dbc, sim%cfg%ndt_dbc) == 0) then
                    pt%rho(1:nb) = max(sim%rho_old(1:nb) + 1.5_wp &
                        * sim%rates%ar(1:nb) * dt - 0.5_wp * sim%rdotm1(1:nb) &
                        * dt, sim%cfg%rho0)
                    pt%te(1:nb) = sim%te0(1:nb) + dt2 * sim%rates%ate(1:nb)
                    sim%rdoto(1:nb) = sim%rates%ar(1:nb)
                    call update_eos(sim, 1_ip, nb)
                    dbc_now = .true.
                    sim%nstep_dbc = 0
                end if
            end if
            call store_positions(sim, nb1, np)
            call evaluate(sim, stat, errmsg)
            if (stat /= SPH_OK) return
            if (sim%cfg%variable_dt == 1) then
                call time_step_test(sim)
            end if
            pt%x(nb1:np) = sim%x0(nb1:np) + dt * sim%xdot(nb1:np) &
                + sim%udot(nb1:np) * dsq / 6 + sim%udoto(nb1:np) * dsq / 3
            pt%z(nb1:np) = sim%z0(nb1:np) + dt * sim%zdot(nb1:np) &
                + sim%wdot(nb1:np) * dsq / 6 + sim%wdoto(nb1:np) * dsq / 3
            pt%u(nb1:np) = sim%u0(nb1:np) + (5 * sim%udot(nb1:np) &
                + 8 * sim%udoto(nb1:np) - sim%udotm1(nb1:np)) * dt / 12
            pt%w(nb1:np) = sim%w0(nb1:np) + (5 * sim%wdot(nb1:np) &
                + 8 * sim%wdoto(nb1:np) - sim%wdotm1(nb1:np)) * dt / 12
            pt%rho(nb1:np) = sim%rho_old(nb1:np) + (5 * sim%rates%ar(nb1:np) &
                + 8 * sim%rdoto(nb1:np) - sim%rdotm1(nb1:np)) * dt / 12
            pt%te(nb1:np) = sim%te0(nb1:np) + dt2 * sim%rates%ate(nb1:np)
            call update_eos(sim, nb1, np)
            if (dbc_now) then
                pt%rho(1:nb) = max(sim%rho_old(1:nb) + (5 * sim%rates%ar(1:nb) &
                    + 8 * sim%rdoto(1:nb) - sim%rdotm1(1:nb)) * dt / 12, &
                    sim%cfg%rho0)
                pt%te(1:nb) = sim%te0(1:nb) + dt2 * sim%rates%ate(1:nb)
                call update_eos(sim, 1_ip, nb)
            end if
        end associate
        call store_positions(sim, nb1, np)
        call move_boundaries(sim, dt)
        ! the next step's dt: the smaller of the two tests
        if (sim%cfg%variable_dt == 1) sim%dt = min(ddt_p, sim%dt_new)
        sim%itime = sim%itime + 1
        sim%time = sim%time + dt
    end subroutine beeman_step

    !> Predictor-corrector: corrected half step, then extrapolation.
    subroutine corrector_finish(sim, dt2, dbc_now)
        type(simulation_t), intent(inout) :: sim
        real(wp), intent(in) :: dt2
        logical, intent(in) :: dbc_now
        integer(ip) :: nb1, np, nb
        np = sim%pt%np; nb = sim%pt%nb; nb1 = nb + 1
        associate (pt => sim%pt, r => sim%rates)
            ! the corrected half step (positions stored at the run's
            ! precision), then the full step from it
            call advance(np - nb, dt2, r%ar(nb1:), r%ate(nb1:), &
                sim%xdot(nb1:), sim%zdot(nb1:), sim%udot(nb1:), &
                sim%wdot(nb1:), sim%x0(nb1:), sim%z0(nb1:), sim%u0(nb1:), &
                sim%w0(nb1:), sim%rho_old(nb1:), sim%te0(nb1:), pt%x(nb1:), &
                pt%z(nb1:), pt%u(nb1:), pt%w(nb1:), pt%rho(nb1:), pt%te(nb1:))
            call store_positions(sim, nb1, np)
            call extrapolate(np - nb, sim%x0(nb1:), sim%z0(nb1:), &
                sim%u0(nb1:), sim%w0(nb1:), sim%rho_old(nb1:), sim%te0(nb1:), &
                pt%x(nb1:), pt%z(nb1:), pt%u(nb1:), pt%w(nb1:), pt%rho(nb1:), &
                pt%te(nb1:))
            call update_eos(sim, nb1, np)
            if (dbc_now) then
                call dbc_half_step(sim, dt2)
                pt%rho(1:nb) = max(2 * pt%rho(1:nb) - sim%rho_old(1:nb), &
                                   sim%cfg%rho0)
                pt%te(1:nb) = 2 * pt%te(1:nb) - sim%te0(1:nb)
                call update_eos(sim, 1_ip, nb)
            end if
        end associate
    end subroutine corrector_finish

    !> Symplectic: density from the implicit-in-eps update, then kick-drift.
    subroutine symplectic_finish(sim, dt, dt2, dbc_now)
        type(simulation_t), intent(inout) :: sim
        real(wp), intent(in) :: dt, dt2
        logical, intent(in) :: dbc_now
        integer(ip) :: nb1, np, nb, i
        real(wp) :: eps_r
        np = sim%pt%np; nb = sim%pt%nb; nb1 = nb + 1
        associate (pt => sim%pt)
            ! (the passes over the fluid on all threads, one entry each)
            !$omp parallel do schedule(static) private(eps_r)
            do i = nb1, np
                eps_r = -sim%rates%ar(i) / pt%rho(i)
                pt%rho(i) = sim%rho_old(i) * (2 - eps_r * dt) / (2 + eps_r * dt)
                pt%te(i) = pt%te(i) + dt2 * sim%rates%ate(i)
            end do
            call update_eos(sim, nb1, np)
            if (dbc_now) then
                do i = 1, nb
                    eps_r = -sim%rates%ar(i) / pt%rho(i)
                    pt%rho(i) = max(sim%rho_old(i) * (2 - eps_r * dt) &
                                    / (2 + eps_r * dt), sim%cfg%rho0)
                    pt%te(i) = pt%te(i) + dt2 * sim%rates%ate(i)
                end do
                call update_eos(sim, 1_ip, nb)
            end if
            call kick(np - nb, dt, sim%u0(nb1:), sim%w0(nb1:), &
                      sim%udot(nb1:), sim%wdot(nb1:), pt%u(nb1:), pt%w(nb1:))
            if (sim%cfg%fp%viscous_implicit) then
                ! the granular viscosity over the step, implicit in u
                call implicit_viscous_step(sim%work, pt%u, pt%w, pt%iflag, &
                                           sim%vcorr, dt, sim%cfg%implicit_tol, &
                                           sim%cfg%implicit_maxit, &
                                           sim%cfg%implicit_omega, &
                                           sim%cg_iters)
                if (sim%cg_iters < 0 .or. sim%cg_iters_max < 0) then
                    sim%cg_iters_max = -1
                else
                    sim%cg_iters_max = max(sim%cg_iters_max, sim%cg_iters)
                end if
            end if
            call drift(np - nb, dt2, sim%x0(nb1:), sim%z0(nb1:), &
                       sim%u0(nb1:), sim%w0(nb1:), pt%u(nb1:), pt%w(nb1:), &
                       pt%x(nb1:), pt%z(nb1:))
        end associate
    end subroutine symplectic_finish

    !> The symplectic step's kick, u = u0 + dt du/dt, for n particles (on
    !> all threads; explicit-shape arrays, as `keep_state`).
    subroutine kick(n, dt, u0, w0, udot, wdot, u, w)
        integer(ip), intent(in) :: n
        real(wp), intent(in) :: dt, u0(n), w0(n), udot(n), wdot(n)
        real(wp), intent(out) :: u(n), w(n)
        integer(ip) :: i
        !$omp parallel do simd schedule(static)
        do i = 1, n
            u(i) = u0(i) + dt * udot(i)
            w(i) = w0(i) + dt * wdot(i)
        end do
    end subroutine kick

    !> The symplectic step's drift, x = x0 + dt2 (u0 + u), for n particles.
    subroutine drift(n, dt2, x0, z0, u0, w0, u, w, x, z)
        integer(ip), intent(in) :: n
        real(wp), intent(in) :: dt2, x0(n), z0(n), u0(n), w0(n), u(n), w(n)
        real(wp), intent(out) :: x(n), z(n)
        integer(ip) :: i
        !$omp parallel do simd schedule(static)
        do i = 1, n
            x(i) = x0(i) + dt2 * (u0(i) + u(i))
            z(i) = z0(i) + dt2 * (w0(i) + w(i))
        end do
    end subroutine drift

    !> Density filter of the fluid, then its pressure and sound speed.
    subroutine apply_density_filter(sim, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        call density_filter(sim%pt, sim%cfg%ker, sim%cfg%density_filter, &
                            sim%search_grid, stat, errmsg)
        if (stat /= SPH_OK) return
        call update_eos(sim, sim%pt%nb + 1, sim%pt%np)
    end subroutine apply_density_filter
end module time_schemes
