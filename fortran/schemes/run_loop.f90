!> The run loop between output events, with SPHysics2D's output timing.
!>
!> `advance` takes steps until something needs Python: a PART or DETPART
!> file is due (returned right after the step, before the density filter,
!> which is where the original writes it), the energy buffer is full, the
!> run has reached tmax, or a user limit (time or step count) is reached.
!> It resumes where it returned on the next call.  After every step the
!> runtime guards check the state; a tripped guard stops with a message
!> that names it, the step, the time and the worst particle.
module run_loop
    use kinds, only: wp, ip, i8
    use status, only: SPH_OK, SPH_VALUE_ERROR, SPH_BLOWUP, set_error
    use simulation, only: simulation_t
    use time_schemes, only: take_step, apply_density_filter, &
                            refresh_pore_pressure, update_eos, sim_prepare
    use boundaries, only: domain_init
    use config, only: config_finalise, BC_REPULSIVE
    use sweep_plan, only: VISC_GRANULAR
    use floating_bodies, only: body_set_prepare
    use riemann, only: RIEMANN_NONE
    implicit none
    private
    public :: sim_initialise, advance, energy_record, ENERGY_CAP, &
              EV_PART, EV_DETAIL, EV_DONE, EV_PAUSE, EV_FLUSH

    integer(ip), parameter :: EV_PART = 1    !< a PART file is due
    integer(ip), parameter :: EV_DETAIL = 2  !< a DETPART file is due
    integer(ip), parameter :: EV_DONE = 3    !< time >= tmax
    integer(ip), parameter :: EV_PAUSE = 4   !< the caller's limit reached
    integer(ip), parameter :: EV_FLUSH = 5   !< energy buffer full
    integer(ip), parameter :: ENERGY_CAP = 256

contains

    !> Derive constants, set p and cs from rho as the original's reader.
    subroutine sim_initialise(sim, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        call config_finalise(sim%cfg, stat, errmsg)
        if (stat /= SPH_OK) return
        if (any(.not. (sim%pt%rho > 0)) .or. any(.not. (sim%pt%mass > 0))) &
            then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'every particle needs a positive density and mass')
            return
        end if
        if (sim%cfg%bc == BC_REPULSIVE) then
            if (.not. allocated(sim%links%prev)) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'repulsive '// &
                               'boundaries need the wall links (set_wall_links)')
                return
            end if
        end if
        if (sim%cfg%mdbc /= 0 .and. .not. allocated(sim%ghosts)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'mdbc needs the '// &
                           'ghost of each fixed wall particle (set_wall_ghosts)')
            return
        end if
        if (sim%cfg%mdbc == 0 .and. allocated(sim%ghosts)) &
            deallocate (sim%ghosts)
        if (sim%cfg%nphase > 0 .and. .not. allocated(sim%phase)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'phase options '// &
                           'were set but not the phase of each particle')
            return
        end if
        if (allocated(sim%phase)) then
            if (maxval(sim%phase) > sim%cfg%nphase) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'a particle '// &
                               'belongs to a phase that has no options')
                return
            end if
        end if
        if (sim%cfg%backpressure == 0 .and. allocated(sim%p_back)) &
            deallocate (sim%p_back)
        if (sim%cfg%backpressure == 2) then
            if (.not. allocated(sim%p_back)) allocate (sim%p_back(sim%pt%np), &
                                                       source=0.0_wp)
            call refresh_pore_pressure(sim)
        end if
        if (allocated(sim%bodies%body)) then
            call prepare_bodies(sim, stat, errmsg)
            if (stat /= SPH_OK) return
        end if
        call update_eos(sim, 1_ip, sim%pt%np)
        call sim_prepare(sim)
        call domain_init(sim%pt, sim%cfg%h, sim%cfg%periodic_x == 1, &
                         sim%cfg%period_gap, sim%domain)
        if (sim%domain%periodic_x) then
            sim%work%grid%periodic_x = .true.
            sim%work%grid%x0 = sim%domain%xmin
            sim%work%grid%length_x = sim%domain%length_x
            sim%search_grid%periodic_x = .true.
            sim%search_grid%x0 = sim%domain%xmin
            sim%search_grid%length_x = sim%domain%length_x
        end if
        sim%dt = sim%cfg%dt
        if (sim%pt%np > sim%pt%nb) then
            sim%e_datum = minval(sim%pt%z(sim%pt%nb + 1:))
            sim%e_initial = mechanical_energy(sim)
        end if
        if (sim%cfg%max_energy_growth < 0) then
            ! external work on the fluid would trip the guard: off then
            if (sim%cfg%body_force_x /= 0 .or. size(sim%paddles) > 0 .or. &
                size(sim%wedges) > 0 .or. allocated(sim%bodies%body)) then
                sim%cfg%max_energy_growth = 0
            else
                sim%cfg%max_energy_growth = 0.25_wp
            end if
        end if
        sim%initialised = .true.
    end subroutine sim_initialise

    !> Check the floating bodies against the scene and set them up.
    subroutine prepare_bodies(sim, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: lo, hi, k
        character(len=300) :: buf
        stat = SPH_OK
        if (sim%cfg%viscosity == VISC_GRANULAR .or. sim%cfg%nphase > 0) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'floating bodies '// &
                           'are not built for granular or multi-phase scenes')
            return
        end if
        if (.not. (sim%cfg%vnorm_mass > 0)) then
            write (buf, '(a,es11.4)') 'vnorm_mass must be positive; got ', &
                sim%cfg%vnorm_mass
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf)); return
        end if
        call body_set_prepare(sim%bodies, sim%pt, sim%cfg%eos%c0, &
                              sim%cfg%position_precision == 1, stat, errmsg)
        if (stat /= SPH_OK) return
        lo = sim%bodies%lo; hi = sim%bodies%hi
        do k = 1, size(sim%gates)
            call refuse_overlap('gate', sim%gates(k)%first, sim%gates(k)%last)
            if (stat /= SPH_OK) return
        end do
        do k = 1, size(sim%paddles)
            call refuse_overlap('paddle', sim%paddles(k)%first, &
                                sim%paddles(k)%last)
            if (stat /= SPH_OK) return
        end do
        do k = 1, size(sim%wedges)
            call refuse_overlap('wedge', sim%wedges(k)%first, &
                                sim%wedges(k)%last)
            if (stat /= SPH_OK) return
        end do
        sim%cfg%fp%floating = .true.
        if (sim%cfg%bc == BC_REPULSIVE) &
            sim%cfg%fp%repulsion_scale = sim%cfg%vnorm_mass
    contains
        subroutine refuse_overlap(what, first, last)
            character(len=*), intent(in) :: what
            integer(ip), intent(in) :: first, last
            if (first > hi .or. last < lo) return
            write (buf, '(a,i0,a,i0,a,i0,a,i0,a)') 'the '//what// &
                ' particles ', first, '..', last, ' overlap the floating '// &
                'bodies'' particles ', lo, '..', hi
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf))
        end subroutine refuse_overlap
    end subroutine prepare_bodies

    !> Energies as SPHysics2D `energy`: fluid then boundary particles,
    !> each kinetic, potential (m g z) and thermal (m e).
    pure function energy_record(sim) result(e)
        type(simulation_t), intent(in) :: sim
        real(wp) :: e(7)
        integer(ip) :: nb
        real(wp) :: g
        g = sim%cfg%gravity
        nb = sim%pt%nb
        associate (pt => sim%pt)
            e(1) = sim%time
            e(2) = sum(0.5_wp * pt%mass(nb + 1:) * (pt%u(nb + 1:)**2 &
                                                    + pt%w(nb + 1:)**2))
            e(3) = sum(g * pt%mass(nb + 1:) * pt%z(nb + 1:))
            e(4) = sum(pt%te(nb + 1:) * pt%mass(nb + 1:))
            ! repulsive boundaries do not take part (the original sums its
            ! evolving particles only)
            nb = merge(0_ip, sim%pt%nb, sim%cfg%bc == BC_REPULSIVE)
            e(5) = sum(0.5_wp * pt%mass(1:nb) * (pt%u(1:nb)**2 + pt%w(1:nb)**2))
            e(6) = sum(g * pt%mass(1:nb) * pt%z(1:nb))
            e(7) = sum(pt%te(1:nb) * pt%mass(1:nb))
        end associate
    end function energy_record

    !> Step until an event (see module doc); `energy` collects the ENERGY
    !> lines due meanwhile (n_energy of them).
    subroutine advance(sim, t_until, max_steps, event, energy, n_energy, &
                       stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        real(wp), intent(in) :: t_until
        integer(i8), intent(in) :: max_steps
        integer(ip), intent(out) :: event
        real(wp), intent(inout) :: energy(:, :)
        integer(ip), intent(inout) :: n_energy
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(i8) :: steps
        real(wp) :: t_before
        logical :: part_due
        stat = SPH_OK
        event = 0
        steps = 0
        do
            select case (sim%resume_at)
            case (0)
                if (.not. (sim%time < sim%cfg%tmax)) then
                    event = EV_DONE; return
                end if
                if (sim%time >= t_until .or. steps >= max_steps) then
                    event = EV_PAUSE; return
                end if
                if (n_energy >= size(energy, 2)) then
                    event = EV_FLUSH; return
                end if
                part_due = (sim%time - sim%cfg%trec_ini) &
                           - sim%cfg%out * sim%ngrab >= sim%cfg%out
                sim%output_step = part_due
                t_before = sim%time
                call take_step(sim, stat, errmsg)
                if (stat /= SPH_OK) return
                steps = steps + 1
                call check_guards(sim, t_before, stat, errmsg)
                if (stat /= SPH_OK) return
                sim%resume_at = 1
                if (part_due) then
                    sim%ngrab = sim%ngrab + 1
                    event = EV_PART; return
                end if
            case (1)
                call after_output(sim, energy, n_energy, stat, errmsg)
                if (stat /= SPH_OK) return
                sim%resume_at = 0
                sim%tdetail = sim%tdetail + sim%dt
                if (sim%time >= sim%cfg%t_sta_det .and. &
                    sim%time <= sim%cfg%t_end_det .and. &
                    sim%tdetail >= sim%cfg%dtrec_det) then
                    sim%tdetail = 0
                    sim%ngrab_det = sim%ngrab_det + 1
                    event = EV_DETAIL; return
                end if
            end select
        end do
    end subroutine advance

    !> Filter and energy bookkeeping that follow the PART output.
    subroutine after_output(sim, energy, n_energy, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        real(wp), intent(inout) :: energy(:, :)
        integer(ip), intent(inout) :: n_energy
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        stat = SPH_OK
        if (sim%cfg%density_filter > 0) then
            if (mod(sim%itime, int(sim%cfg%ndt_filter, i8)) == 0) then
                call apply_density_filter(sim, stat, errmsg)
                if (stat /= SPH_OK) return
            end if
        end if
        if (sim%grab_e > sim%cfg%out .or. sim%time == sim%cfg%trec_ini) then
            n_energy = n_energy + 1
            energy(:, n_energy) = energy_record(sim)
            sim%grab_e = 0
        else
            sim%grab_e = sim%grab_e + sim%dt
        end if
    end subroutine after_output

    !> Kinetic plus potential energy of the fluid, potential measured from
    !> the datum (the lowest fluid particle at the start).
    pure real(wp) function mechanical_energy(sim) result(e)
        type(simulation_t), intent(in) :: sim
        integer(ip) :: nb
        nb = sim%pt%nb
        associate (pt => sim%pt)
            e = sum(pt%mass(nb + 1:) * (0.5_wp * (pt%u(nb + 1:)**2 &
                    + pt%w(nb + 1:)**2) + sim%cfg%gravity &
                    * (pt%z(nb + 1:) - sim%e_datum)))
        end associate
    end function mechanical_energy

    !> Runtime guards: a non-converged implicit viscous solve, non-finite
    !> time step and fields, density band, lost fraction, dt, energy growth.
    subroutine check_guards(sim, t_before, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        real(wp), intent(in) :: t_before   !< the time the step started from
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: i, worst, nfluid, nbad
        real(wp) :: dev, worst_dev
        character(len=400) :: buf
        stat = SPH_OK
        if (sim%cg_iters < 0) then
            write (buf, '(a,i0,a,es14.7,a,i0,a,es9.2)') 'guard "implicit '// &
                'viscosity": step ', sim%itime, ', t = ', sim%time, &
                ': the conjugate gradients did not converge in ', &
                sim%cfg%implicit_maxit, ' iterations to the relative '// &
                'residual ', sim%cfg%implicit_tol
            call set_error(stat, errmsg, SPH_BLOWUP, trim(buf)); return
        end if
        if (.not. (sim%dt > 0 .and. sim%dt <= huge(1.0_wp) .and. &
                   abs(sim%time) <= huge(1.0_wp))) then
            ! a NaN rate reaches the time step before the fields
            write (buf, '(a,i0,a,es14.7,a,es11.3,a,es11.3,a,es11.3,a)') &
                'guard "non-finite": step ', sim%itime, ' from t = ', t_before, &
                ': the next time step dt = ', sim%dt, ' (force criterion ', &
                sim%dt_1, ', sound and viscosity criterion ', sim%dt_2, &
                ') is not a positive number: a rate became NaN or Inf'
            call set_error(stat, errmsg, SPH_BLOWUP, trim(buf)); return
        end if
        associate (pt => sim%pt)
            ! (the counts on all threads; the worst particle, when there is
            ! one, found after)
            nbad = 0
            !$omp parallel do schedule(static) reduction(+:nbad)
            do i = 1, pt%np
                if (.not. finite_state(i)) nbad = nbad + 1
            end do
            if (nbad > 0) then
                do worst = 1, pt%np
                    if (.not. finite_state(worst)) exit
                end do
                write (buf, '(a,i0,a,es14.7,a,i0,a,i0,a,5es11.3)') &
                    'guard "non-finite": step ', sim%itime, ', t = ', &
                    sim%time, ': ', nbad, ' particles have NaN or Inf; '// &
                    'first is particle ', worst, ' with x z u w rho =', &
                    pt%x(worst), pt%z(worst), pt%u(worst), pt%w(worst), &
                    pt%rho(worst)
                call set_error(stat, errmsg, SPH_BLOWUP, trim(buf)); return
            end if
            nbad = 0
            !$omp parallel do schedule(static) reduction(+:nbad)
            do i = pt%nb + 1, pt%np
                if (density_out_of_band(i)) nbad = nbad + 1
            end do
            if (nbad > 0) then
                worst = 0; worst_dev = 0
                do i = pt%nb + 1, pt%np
                    if (.not. density_out_of_band(i)) cycle
                    dev = abs(pt%rho(i) / reference_density(i) - 1)
                    if (dev > worst_dev) then
                        worst = i; worst_dev = dev
                    end if
                end do
                write (buf, '(a,i0,a,es14.7,a,i0,a,f5.3,a,f5.3,a,i0,a,es11.4,a,'// &
                       '2es12.4)') 'guard "density": step ', sim%itime, &
                    ', t = ', sim%time, ': ', nbad, &
                    ' fluid particles outside rho/rho0 in [', &
                    sim%cfg%rho_min_ratio, ', ', sim%cfg%rho_max_ratio, &
                    ']; worst is particle ', worst, ' with rho = ', &
                    pt%rho(worst), ' at x z =', pt%x(worst), pt%z(worst)
                call set_error(stat, errmsg, SPH_BLOWUP, trim(buf)); return
            end if
            nfluid = pt%np - pt%nb
            if (nfluid > 0) then
                if (real(sim%lost%count, wp) > &
                    sim%cfg%max_lost_fraction * nfluid) then
                    write (buf, '(a,i0,a,es14.7,a,i0,a,i0,a,f0.3,a,i0,a,'// &
                           '2es12.4)') 'guard "lost particles": step ', &
                        sim%itime, ', t = ', sim%time, ': ', sim%lost%count, &
                        ' of ', nfluid, ' fluid particles have left the '// &
                        'domain (limit fraction ', sim%cfg%max_lost_fraction, &
                        '); first was particle ', sim%lost%index(1), &
                        ' at x z =', sim%lost%x(1), sim%lost%z(1)
                    call set_error(stat, errmsg, SPH_BLOWUP, trim(buf)); return
                end if
            end if
            if (sim%cfg%max_energy_growth > 0 .and. sim%e_initial > 0) then
                dev = mechanical_energy(sim) / sim%e_initial - 1
                if (dev > sim%cfg%max_energy_growth) then
                    write (buf, '(a,i0,a,es14.7,a,f0.1,a,f0.1,a)') &
                        'guard "energy": step ', sim%itime, ', t = ', &
                        sim%time, ': the fluid''s kinetic + potential '// &
                        'energy has grown by ', 100 * dev, ' % (limit ', &
                        100 * sim%cfg%max_energy_growth, ' %): the scheme '// &
                        'creates energy (time step too large?)'
                    call set_error(stat, errmsg, SPH_BLOWUP, trim(buf)); return
                end if
            end if
            if (sim%dt < sim%cfg%dt_min) then
                write (buf, '(a,i0,a,es14.7,a,es11.4,a,es11.4,a,es11.4,a,'// &
                       'es11.4)') 'guard "time step": step ', sim%itime, &
                    ', t = ', sim%time, ': dt = ', sim%dt, &
                    ' fell below dt_min = ', sim%cfg%dt_min, &
                    ' (force limit dt1 = ', sim%dt_1, ', sound/viscous dt2 = ', &
                    sim%dt_2
                call set_error(stat, errmsg, SPH_BLOWUP, trim(buf)); return
            end if
        end associate
    contains
        !> Particle i's position, velocity and density are finite numbers.
        pure logical function finite_state(i)
            integer(ip), intent(in) :: i
            finite_state = abs(sim%pt%x(i)) <= huge(1.0_wp) .and. &
                           abs(sim%pt%z(i)) <= huge(1.0_wp) .and. &
                           abs(sim%pt%u(i)) <= huge(1.0_wp) .and. &
                           abs(sim%pt%w(i)) <= huge(1.0_wp) .and. &
                           abs(sim%pt%rho(i)) <= huge(1.0_wp)
        end function finite_state

        !> The reference density of fluid particle i: its phase's.
        pure real(wp) function reference_density(i) result(rref)
            integer(ip), intent(in) :: i
            rref = sim%cfg%rho0
            if (allocated(sim%phase)) rref = sim%phase_rho0(sim%phase(i))
        end function reference_density

        !> Fluid particle i is in the sweep and its density outside the
        !> band (rho_min_ratio, rho_max_ratio) of its reference density.
        pure logical function density_out_of_band(i) result(out)
            integer(ip), intent(in) :: i
            real(wp) :: rref
            out = .false.
            if (sim%pt%iflag(i) == 0) return
            rref = reference_density(i)
            out = sim%pt%rho(i) < sim%cfg%rho_min_ratio * rref .or. &
                  sim%pt%rho(i) > sim%cfg%rho_max_ratio * rref
        end function density_out_of_band
    end subroutine check_guards
end module run_loop
