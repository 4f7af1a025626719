!> The flat interface that f2py wraps: the only module Python sees.
!>
!> Simulations live in module-private slots addressed by an integer
!> handle.  Every entry point takes plain scalars and explicit-shape
!> arrays of C kinds and reports failure through (stat, errmsg); nothing
!> here stops the Python process.  No physics is done here.
module api
    use, intrinsic :: iso_c_binding, only: c_int, c_double
    use kinds, only: wp, ip, i8
    use status, only: SPH_OK, SPH_VALUE_ERROR, SPH_STATE_ERROR, set_error
    use particles, only: NFIELD, F_X, F_Z, F_U, F_W, F_RHO, F_P, F_MASS, F_TE
    use simulation, only: simulation_t, sim_allocate, sim_memory, NCLOCK, &
                          CLOCK_NAMES, clock_value
    use config, only: config_set_int, config_set_real, phase_set_real, &
                      phase_set_int
    use moving_boundaries, only: gate_t, paddle_t, wedge_t
    use floating_bodies, only: floating_body_t, body_state, body_restart, &
                               N_BODY_STATE
    use run_loop, only: sim_initialise, advance_sim => advance, energy_record
    use checkpoint, only: ckpt_visit, resume_from_output, CK_QUERY, CK_GET, &
                          CK_PUT
    use threads, only: HAVE_THREADS, max_threads, set_max_threads
    implicit none
    private
    public :: create, destroy, set_int, set_real, add_gate, set_state, &
              get_state, initialise, advance, get_clock, get_lost, &
              energy_now, nfield_expected, set_wall_links, &
              set_wall_ghosts, clock_size, &
              clock_name, set_phases, set_phase_real, set_phase_int, &
              set_backpressure, get_field, add_paddle, add_wedge, &
              memory_bytes, checkpoint_query, checkpoint_get, &
              checkpoint_put, restart_from_output, add_floating_body, &
              get_floating_bodies, set_floating_body, set_threads, get_threads

    type :: slot_t
        type(simulation_t), allocatable :: sim
    end type slot_t

    type(slot_t), allocatable, target, save :: slots(:)

contains

    !> Number of state columns this build expects.
    subroutine nfield_expected(nf)
        integer(c_int), intent(out) :: nf
        nf = NFIELD
    end subroutine nfield_expected

    !> New simulation of np particles (nbf fixed, nb - nbf moving boundary).
    subroutine create(np, nb, nbf, handle, stat, errmsg)
        integer(c_int), intent(in) :: np, nb, nbf
        integer(c_int), intent(out) :: handle
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        type(slot_t), allocatable :: grown(:)
        integer :: k
        errmsg = ''
        stat = SPH_OK
        handle = 0
        if (np < 1 .or. nb < 0 .or. nbf < 0 .or. nbf > nb .or. nb > np) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'need np >= 1 and 0 <= nbf <= nb <= np')
            return
        end if
        if (.not. allocated(slots)) allocate (slots(4))
        do k = 1, size(slots)
            if (.not. allocated(slots(k)%sim)) exit
        end do
        if (k > size(slots)) then
            allocate (grown(2 * size(slots)))
            do k = 1, size(slots)
                call move_alloc(slots(k)%sim, grown(k)%sim)
            end do
            call move_alloc(grown, slots)
            k = size(slots) / 2 + 1
        end if
        allocate (slots(k)%sim)
        call sim_allocate(slots(k)%sim, int(np, ip), int(nb, ip), int(nbf, ip))
        handle = k
    end subroutine create

    !> Free a simulation; unknown handles are ignored.
    subroutine destroy(handle)
        integer(c_int), intent(in) :: handle
        if (.not. allocated(slots)) return
        if (handle < 1 .or. handle > size(slots)) return
        if (allocated(slots(handle)%sim)) deallocate (slots(handle)%sim)
    end subroutine destroy

    logical function valid(handle, stat, errmsg)
        integer(c_int), intent(in) :: handle
        integer(c_int), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        valid = .false.
        stat = SPH_OK
        if (allocated(slots)) then
            if (handle >= 1 .and. handle <= size(slots)) then
                valid = allocated(slots(handle)%sim)
            end if
        end if
        if (.not. valid) call set_error(stat, errmsg, SPH_STATE_ERROR, &
                                        'no simulation with this handle')
    end function valid

    !> Set an integer option by name (see `config`).
    subroutine set_int(handle, name, value, stat, errmsg)
        integer(c_int), intent(in) :: handle
        character(len=*), intent(in) :: name
        integer(c_int), intent(in) :: value
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        call config_set_int(slots(handle)%sim%cfg, name, int(value, ip), &
                            stat, errmsg)
    end subroutine set_int

    !> Set a real option by name (see `config`).
    subroutine set_real(handle, name, value, stat, errmsg)
        integer(c_int), intent(in) :: handle
        character(len=*), intent(in) :: name
        real(c_double), intent(in) :: value
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        call config_set_real(slots(handle)%sim%cfg, name, real(value, wp), &
                             stat, errmsg)
    end subroutine set_real

    !> A gate: particles first..last move at (vx, vz) from time t0.
    subroutine add_gate(handle, first, last, vx, vz, t0, stat, errmsg)
        integer(c_int), intent(in) :: handle, first, last
        real(c_double), intent(in) :: vx, vz, t0
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        type(gate_t) :: g
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (sim => slots(handle)%sim)
            if (first < sim%pt%nbf + 1 .or. last > sim%pt%nb .or. &
                first > last) then
                write (errmsg, '(a,i0,a,i0,a,i0,a,i0)') 'gate particles ', &
                    first, '..', last, ' are not within the moving '// &
                    'boundary range ', sim%pt%nbf + 1, '..', sim%pt%nb
                stat = SPH_VALUE_ERROR
                return
            end if
            g%first = first; g%last = last
            g%vx = vx; g%vz = vz; g%t0 = t0
            sim%gates = [sim%gates, g]
        end associate
    end subroutine add_gate

    !> Wall neighbours of the nb boundary particles (repulsive boundaries):
    !> the previous and next particle along the wall, 1-based; a particle
    !> that is its own neighbour ends a wall.
    subroutine set_wall_links(handle, nb, prev, next, stat, errmsg)
        integer(c_int), intent(in) :: handle, nb
        integer(c_int), intent(in) :: prev(nb), next(nb)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (sim => slots(handle)%sim)
            if (nb /= sim%pt%nb) then
                write (errmsg, '(a,i0,a,i0)') 'wall links for ', nb, &
                    ' boundary particles; the run has ', sim%pt%nb
                stat = SPH_VALUE_ERROR
                return
            end if
            ! (1..np, not 1..nb: the original's wedge ends on a fluid
            ! particle, and a faithful port keeps the normal that gives)
            if (any(prev < 1) .or. any(prev > sim%pt%np) .or. &
                any(next < 1) .or. any(next > sim%pt%np)) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'wall links '// &
                               'must be particle indices 1..np')
                return
            end if
            sim%links%prev = prev
            sim%links%next = next
        end associate
    end subroutine set_wall_links

    !> mDBC: the vector from each of the nb wall particles to its ghost,
    !> its mirror across the wall into the fluid (gx = gz = 0: no ghost, the
    !> particle stays a dynamic boundary particle; so for a wall that turns).
    subroutine set_wall_ghosts(handle, nb, gx, gz, stat, errmsg)
        integer(c_int), intent(in) :: handle, nb
        real(c_double), intent(in) :: gx(nb), gz(nb)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (sim => slots(handle)%sim)
            if (nb /= sim%pt%nb) then
                write (errmsg, '(a,i0,a,i0)') 'wall ghosts for ', nb, &
                    ' wall particles; the run has ', sim%pt%nb
                stat = SPH_VALUE_ERROR
                return
            end if
            if (.not. all(abs(gx) <= huge(1.0_wp) .and. &
                          abs(gz) <= huge(1.0_wp))) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'wall ghosts '// &
                               'must be finite')
                return
            end if
            if (allocated(sim%ghosts)) deallocate (sim%ghosts)
            allocate (sim%ghosts(2, nb))
            sim%ghosts(1, :) = gx
            sim%ghosts(2, :) = gz
        end associate
    end subroutine set_wall_ghosts

    !> Phase of each particle for a multi-phase scene: 0 for boundary
    !> particles, 1..4 for fluid particles (see set_phase_real).
    subroutine set_phases(handle, np, phase, stat, errmsg)
        integer(c_int), intent(in) :: handle, np
        integer(c_int), intent(in) :: phase(np)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (sim => slots(handle)%sim)
            if (np /= sim%pt%np) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                               'one phase per particle is needed')
                return
            end if
            if (any(phase(1:sim%pt%nb) /= 0) .or. &
                any(phase(sim%pt%nb + 1:) < 1) .or. any(phase > 4)) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'phases: 0 '// &
                               'for boundary particles, 1 to 4 for fluid')
                return
            end if
            sim%phase = phase
        end associate
    end subroutine set_phases

    !> Real option of phase k: rho0, b, gamma, nu, mu_s, mu_2, i0, grain_d,
    !> grain_rho, alpha_r, eta_max.
    subroutine set_phase_real(handle, k, name, value, stat, errmsg)
        integer(c_int), intent(in) :: handle, k
        character(len=*), intent(in) :: name
        real(c_double), intent(in) :: value
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        call phase_set_real(slots(handle)%sim%cfg, int(k, ip), name, &
                            real(value, wp), stat, errmsg)
    end subroutine set_phase_real

    !> Integer option of phase k: granular (1: mu(I) material).
    subroutine set_phase_int(handle, k, name, value, stat, errmsg)
        integer(c_int), intent(in) :: handle, k, value
        character(len=*), intent(in) :: name
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        call phase_set_int(slots(handle)%sim%cfg, int(k, ip), name, &
                           int(value, ip), stat, errmsg)
    end subroutine set_phase_int

    !> Backpressure of each particle (Pa), added to its EOS pressure.
    subroutine set_backpressure(handle, np, p_back, stat, errmsg)
        integer(c_int), intent(in) :: handle, np
        real(c_double), intent(in) :: p_back(np)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (sim => slots(handle)%sim)
            if (np /= sim%pt%np) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                               'one backpressure per particle is needed')
                return
            end if
            sim%p_back = p_back
        end associate
    end subroutine set_backpressure



    !> A derived field of the last evaluation, by name: cs, eta (apparent
    !> viscosity), dudx, dudz, dwdx, dwdz (velocity gradients), conc (solid
    !> concentration), swab (kernel-correction sums, self excluded), ax, az
    !> (interaction acceleration), ar (drho/dt).
    !> Fields the scene does not compute are an error.
    subroutine get_field(handle, name, np, out, stat, errmsg)
        integer(c_int), intent(in) :: handle, np
        character(len=*), intent(in) :: name
        real(c_double), intent(out) :: out(np)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        out = 0
        if (.not. valid(handle, stat, errmsg)) return
        associate (sim => slots(handle)%sim)
            if (np /= sim%pt%np) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                               'the output array needs one value per particle')
                return
            end if
            select case (name)
            case ('cs'); out = sim%pt%cs
            case ('ax'); out = sim%rates%ax
            case ('az'); out = sim%rates%az
            case ('ar'); out = sim%rates%ar
            case ('av')
                if (size(sim%rates%av) == np) then
                    out = sim%rates%av
                else
                    stat = SPH_VALUE_ERROR
                end if
            case ('eta')
                if (allocated(sim%eta)) then
                    out = sim%eta
                else
                    stat = SPH_VALUE_ERROR
                end if
            case ('dudx', 'dudz', 'dwdx', 'dwdz')
                if (allocated(sim%rates%dudx)) then
                    select case (name)
                    case ('dudx'); out = sim%rates%dudx
                    case ('dudz'); out = sim%rates%dudz
                    case ('dwdx'); out = sim%rates%dwdx
                    case default; out = sim%rates%dwdz
                    end select
                else
                    stat = SPH_VALUE_ERROR
                end if
            case ('vort')
                if (size(sim%rates%vort) == np) then
                    out = sim%rates%vort
                else
                    stat = SPH_VALUE_ERROR
                end if
            case ('swab')
                if (size(sim%rates%swab) == np) then
                    out = sim%rates%swab
                else
                    stat = SPH_VALUE_ERROR
                end if
            case ('p_back')
                if (allocated(sim%p_back)) then
                    out = sim%p_back
                else
                    stat = SPH_VALUE_ERROR
                end if
            case ('conc')
                if (size(sim%rates%conc) == np) then
                    out = sim%rates%conc
                else
                    stat = SPH_VALUE_ERROR
                end if
            case default
                call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                               'unknown field "'//name//'"')
                return
            end select
            if (stat /= SPH_OK) errmsg = 'this scene does not compute "'// &
                                         name//'"'
        end associate
    end subroutine get_field

    !> A wavemaker paddle over moving boundary particles first..last:
    !> kind 1 piston (amp, period, t_start per frequency), 2 piston-flap
    !> (xc, swl, flap_length, stroke, period(1)), 3 table (tab_t, tab_x,
    !> tab_u).  Call after set_state (the piston keeps the initial x).
    subroutine add_paddle(handle, kind, first, last, xc, swl, flap_length, &
                          stroke, nf, amp, period, t_start, nt, tab_t, tab_x, &
                          tab_u, stat, errmsg)
        integer(c_int), intent(in) :: handle, kind, first, last, nf, nt
        real(c_double), intent(in) :: xc, swl, flap_length, stroke
        real(c_double), intent(in) :: amp(nf), period(nf), t_start(nf)
        real(c_double), intent(in) :: tab_t(nt), tab_x(nt), tab_u(nt)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        type(paddle_t) :: pd
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (sim => slots(handle)%sim)
            if (first < sim%pt%nbf + 1 .or. last > sim%pt%nb .or. &
                first > last .or. kind < 1 .or. kind > 3) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'paddle: kind '// &
                               '1..3 over moving boundary particles')
                return
            end if
            if ((kind /= 3 .and. (nf < 1 .or. any(.not. period > 0))) .or. &
                (kind == 3 .and. nt < 2)) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'paddle: '// &
                               'positive periods, or a table of 2+ rows')
                return
            end if
            pd%kind = kind; pd%first = first; pd%last = last
            pd%xc = xc; pd%swl = swl; pd%flap_length = flap_length
            pd%stroke = stroke
            pd%amp = amp; pd%period = period; pd%t_start = t_start
            pd%tab_t = tab_t; pd%tab_x = tab_x; pd%tab_u = tab_u
            pd%x_ini = sim%pt%x(first:last)
            sim%paddles = [sim%paddles, pd]
        end associate
    end subroutine add_paddle

    !> The sliding wedge over moving boundary particles first..last, its
    !> path slope and its table of (time, distance slid); after set_state.
    subroutine add_wedge(handle, first, last, slope, nt, tab_t, tab_x, stat, &
                         errmsg)
        integer(c_int), intent(in) :: handle, first, last, nt
        real(c_double), intent(in) :: slope
        real(c_double), intent(in) :: tab_t(nt), tab_x(nt)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        type(wedge_t) :: wg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (sim => slots(handle)%sim)
            if (first < sim%pt%nbf + 1 .or. last > sim%pt%nb .or. &
                first > last .or. nt < 2) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, 'wedge: moving '// &
                               'boundary particles and a table of 2+ rows')
                return
            end if
            wg%first = first; wg%last = last; wg%slope = slope
            wg%tab_t = tab_t; wg%tab_x = tab_x
            wg%x_ini = sim%pt%x(first:last); wg%z_ini = sim%pt%z(first:last)
            sim%wedges = [sim%wedges, wg]
        end associate
    end subroutine add_wedge

    !> A floating body over moving boundary particles first..last (after
    !> the previous body's last): mass M, inertia I about its centre
    !> (xc, zc), velocity (u, w), rotation rate omega (u = U + omega z',
    !> w = W - omega x'), Coulomb friction; its dimensions, density and
    !> specific weight are carried for the output files.  Before initialise.
    subroutine add_floating_body(handle, first, last, mass, inertia, x_size, &
                                 z_size, density, specific_weight, friction, &
                                 xc, zc, u, w, omega, stat, errmsg)
        integer(c_int), intent(in) :: handle, first, last
        real(c_double), intent(in) :: mass, inertia, x_size, z_size, density, &
                                      specific_weight, friction, xc, zc, u, w, &
                                      omega
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        type(floating_body_t) :: b
        type(floating_body_t), allocatable :: grown(:)
        integer :: n
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (sim => slots(handle)%sim)
            if (sim%initialised) then
                call set_error(stat, errmsg, SPH_STATE_ERROR, 'floating '// &
                               'bodies are added before initialise')
                return
            end if
            n = 0
            if (allocated(sim%bodies%body)) n = size(sim%bodies%body)
            if (first < sim%pt%nbf + 1 .or. last > sim%pt%nb .or. &
                first >= last) then
                write (errmsg, '(a,i0,a,i0,a,i0,a,i0,a,i0)') 'floating body ', &
                    n + 1, ': particles ', first, '..', last, ' are not two '// &
                    'or more of the moving boundary particles ', &
                    sim%pt%nbf + 1, '..', sim%pt%nb
                stat = SPH_VALUE_ERROR
                return
            end if
            if (.not. (mass > 0 .and. inertia > 0 .and. friction >= 0)) then
                write (errmsg, '(a,i0,a,3es12.4)') 'floating body ', n + 1, &
                    ' needs a positive mass and inertia and a friction '// &
                    'coefficient >= 0; got', mass, inertia, friction
                stat = SPH_VALUE_ERROR
                return
            end if
            b = floating_body_t(first=first, last=last, mass=mass, &
                                inertia=inertia, x_size=x_size, z_size=z_size, &
                                density=density, &
                                specific_weight=specific_weight, &
                                friction=friction, xc=xc, zc=zc, u=u, w=w, &
                                omega=omega)
            allocate (grown(n + 1))
            if (n > 0) grown(1:n) = sim%bodies%body
            grown(n + 1) = b
            call move_alloc(grown, sim%bodies%body)
        end associate
    end subroutine add_floating_body

    !> The floating bodies' state, one column each (see
    !> `floating_bodies::body_state`); n is how many the run has (at most
    !> cap are returned).
    subroutine get_floating_bodies(handle, cap, state, n, stat, errmsg)
        integer(c_int), intent(in) :: handle, cap
        ! (17 = N_BODY_STATE, spelled out for f2py)
        real(c_double), intent(out) :: state(17, cap)
        integer(c_int), intent(out) :: n, stat
        character(len=512), intent(out) :: errmsg
        real(wp) :: st(N_BODY_STATE, cap)
        errmsg = ''
        n = 0
        state = 0
        if (.not. valid(handle, stat, errmsg)) return
        if (N_BODY_STATE /= 17) then
            call set_error(stat, errmsg, SPH_STATE_ERROR, 'build mismatch: '// &
                           'N_BODY_STATE is not 17')
            return
        end if
        associate (sim => slots(handle)%sim)
            if (.not. allocated(sim%bodies%body)) return
            n = size(sim%bodies%body)
            call body_state(sim%bodies, st)
            state = st
        end associate
    end subroutine get_floating_bodies

    !> Restart floating body k (1-based) with centre (xc, zc), velocity
    !> (u, w) and rotation rate omega, its particles where the state now
    !> puts them (see `floating_bodies::body_restart`).  After initialise
    !> and set_state.
    subroutine set_floating_body(handle, k, xc, zc, u, w, omega, stat, errmsg)
        integer(c_int), intent(in) :: handle, k
        real(c_double), intent(in) :: xc, zc, u, w, omega
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        integer :: n
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (sim => slots(handle)%sim)
            if (.not. sim%initialised) then
                call set_error(stat, errmsg, SPH_STATE_ERROR, 'initialise '// &
                               'must be called before a floating body is set')
                return
            end if
            n = 0
            if (allocated(sim%bodies%body)) n = size(sim%bodies%body)
            if (k < 1 .or. k > n) then
                write (errmsg, '(a,i0,a,i0,a)') 'floating body ', k, &
                    ': the run has ', n, ' bodies'
                stat = SPH_VALUE_ERROR
                return
            end if
            if (.not. (abs(xc) < huge(xc) .and. abs(zc) < huge(zc) .and. &
                       abs(u) < huge(u) .and. abs(w) < huge(w) .and. &
                       abs(omega) < huge(omega))) then
                write (errmsg, '(a,i0,a)') 'floating body ', k, &
                    ': the centre, velocity and rotation rate must be finite'
                stat = SPH_VALUE_ERROR
                return
            end if
            call body_restart(sim%bodies, sim%pt, sim%domain, int(k, ip), &
                              real(xc, wp), real(zc, wp), real(u, wp), &
                              real(w, wp), real(omega, wp))
        end associate
    end subroutine set_floating_body

    !> Bytes the core has allocated for this simulation: particles and
    !> integrator, rates, sweep work, optional physics.
    subroutine memory_bytes(handle, bytes, stat, errmsg)
        integer(c_int), intent(in) :: handle
        real(c_double), intent(out) :: bytes(4)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        bytes = 0
        if (.not. valid(handle, stat, errmsg)) return
        bytes = sim_memory(slots(handle)%sim)
    end subroutine memory_bytes

    !> Copy the state in: columns x z u w rho p mass te; iflag 1 = active.
    subroutine set_state(handle, np, nf, state, iflag, stat, errmsg)
        integer(c_int), intent(in) :: handle, np, nf
        real(c_double), intent(in) :: state(np, nf)
        integer(c_int), intent(in) :: iflag(np)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (pt => slots(handle)%sim%pt)
            if (np /= pt%np .or. nf /= NFIELD) then
                write (errmsg, '(a,i0,a,i0,a,i0,a,i0,a)') 'state must be (', &
                    pt%np, ', ', NFIELD, '); got (', np, ', ', nf, ')'
                stat = SPH_VALUE_ERROR
                return
            end if
            pt%x = state(:, F_X); pt%z = state(:, F_Z)
            pt%u = state(:, F_U); pt%w = state(:, F_W)
            pt%rho = state(:, F_RHO); pt%p = state(:, F_P)
            pt%mass = state(:, F_MASS); pt%te = state(:, F_TE)
            pt%iflag = iflag
        end associate
        ! (the sweep's pair list is of the old state)
        slots(handle)%sim%work%list_ok = .false.
    end subroutine set_state

    !> Copy the state out (same layout as `set_state`).
    subroutine get_state(handle, np, nf, state, iflag, stat, errmsg)
        integer(c_int), intent(in) :: handle, np, nf
        real(c_double), intent(inout) :: state(np, nf)
        integer(c_int), intent(inout) :: iflag(np)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        associate (pt => slots(handle)%sim%pt)
            if (np /= pt%np .or. nf /= NFIELD) then
                call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                               'state array has the wrong shape')
                return
            end if
            state(:, F_X) = pt%x; state(:, F_Z) = pt%z
            state(:, F_U) = pt%u; state(:, F_W) = pt%w
            state(:, F_RHO) = pt%rho; state(:, F_P) = pt%p
            state(:, F_MASS) = pt%mass; state(:, F_TE) = pt%te
            ! Vila's form: the particle mass V rho evolves (pt%mass keeps the
            ! initial one, which XSPH and the energies use, as the original)
            if (allocated(slots(handle)%sim%vmass)) state(:, F_MASS) = &
                slots(handle)%sim%vmass
            iflag = pt%iflag
        end associate
    end subroutine get_state

    !> Check options, derive constants; call after options and state.
    subroutine initialise(handle, stat, errmsg)
        integer(c_int), intent(in) :: handle
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        integer(ip) :: st
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        call sim_initialise(slots(handle)%sim, st, errmsg)
        stat = st
    end subroutine initialise

    !> Run until an event; energy(:, 1:n_energy) are the ENERGY lines due.
    subroutine advance(handle, t_until, max_steps, ncap, energy, n_energy, &
                       event, stat, errmsg)
        integer(c_int), intent(in) :: handle, max_steps, ncap
        real(c_double), intent(in) :: t_until
        real(c_double), intent(inout) :: energy(7, ncap)
        integer(c_int), intent(out) :: n_energy, event
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        integer(ip) :: st, ev, ne
        real(wp) :: e(7, ncap)
        errmsg = ''
        n_energy = 0
        event = 0
        if (.not. valid(handle, stat, errmsg)) return
        if (.not. slots(handle)%sim%initialised) then
            call set_error(stat, errmsg, SPH_STATE_ERROR, &
                           'initialise must be called before advance')
            return
        end if
        ne = 0
        call advance_sim(slots(handle)%sim, real(t_until, wp), &
                         int(max_steps, i8), ev, e, ne, st, errmsg)
        energy(:, 1:ne) = e(:, 1:ne)
        n_energy = ne
        event = ev
        stat = st
    end subroutine advance

    !> The clock and counters (`CLOCK_NAMES` in `simulation`), the first n
    !> of them in the order `clock_name` gives.
    subroutine get_clock(handle, n, info, stat, errmsg)
        integer(c_int), intent(in) :: handle, n
        real(c_double), intent(out) :: info(n)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        integer :: k
        errmsg = ''
        info = 0
        if (.not. valid(handle, stat, errmsg)) return
        do k = 1, min(int(n), NCLOCK)
            info(k) = clock_value(slots(handle)%sim, CLOCK_NAMES(k))
        end do
    end subroutine get_clock

    !> How many entries the clock has.
    subroutine clock_size(n)
        integer(c_int), intent(out) :: n
        n = NCLOCK
    end subroutine clock_size

    !> The name of clock entry k (1..clock_size), blank past the last.
    subroutine clock_name(k, name)
        integer(c_int), intent(in) :: k
        character(len=16), intent(out) :: name
        name = ''
        if (k >= 1 .and. k <= NCLOCK) name = CLOCK_NAMES(k)
    end subroutine clock_name

    !> The lost particles not yet returned (at most cap of them).
    subroutine get_lost(handle, cap, idx, t, x, z, n, stat, errmsg)
        integer(c_int), intent(in) :: handle, cap
        integer(c_int), intent(out) :: idx(cap)
        real(c_double), intent(out) :: t(cap), x(cap), z(cap)
        integer(c_int), intent(out) :: n, stat
        character(len=512), intent(out) :: errmsg
        integer(ip) :: k, last
        errmsg = ''
        n = 0
        idx = 0; t = 0; x = 0; z = 0
        if (.not. valid(handle, stat, errmsg)) return
        associate (lost => slots(handle)%sim%lost)
            last = min(lost%count, size(lost%index))
            do k = lost%logged + 1, last
                if (n >= cap) exit
                n = n + 1
                idx(n) = lost%index(k); t(n) = lost%time(k)
                x(n) = lost%x(k); z(n) = lost%z(k)
            end do
            lost%logged = lost%logged + n
        end associate
    end subroutine get_lost

    !> The ENERGY line of the current state.
    subroutine energy_now(handle, e, stat, errmsg)
        integer(c_int), intent(in) :: handle
        real(c_double), intent(out) :: e(7)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        errmsg = ''
        e = 0
        if (.not. valid(handle, stat, errmsg)) return
        e = energy_record(slots(handle)%sim)
    end subroutine energy_now

    !> Threads for the pair sweep from now on, for every simulation of the
    !> process (OpenMP's own setting; the results do not depend on it).
    !> n < 1 is refused; a core built without OpenMP keeps one thread.
    subroutine set_threads(n, stat, errmsg)
        integer(c_int), intent(in) :: n
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        character(len=80) :: buf
        errmsg = ''
        stat = SPH_OK
        ! (thousands of threads exhaust the process's stacks; more than a
        ! thousand would each get a sliver of a chunk)
        if (n < 1 .or. n > 1024) then
            write (buf, '(a,i0)') 'threads must be 1 to 1024, not ', n
            call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf))
            return
        end if
        call set_max_threads(int(n, ip))
    end subroutine set_threads

    !> Threads the next sweep will use (1 without OpenMP), and whether the
    !> core was built with OpenMP (1) or not (0).
    subroutine get_threads(n, with_openmp)
        integer(c_int), intent(out) :: n, with_openmp
        n = int(max_threads(), c_int)
        with_openmp = merge(1_c_int, 0_c_int, HAVE_THREADS)
    end subroutine get_threads


    ! ---------------------------------------------------------------------
    ! Checkpoint and restart (see the `checkpoint` module)
    ! ---------------------------------------------------------------------

    !> Checkpoint entry k (1, 2, ...): its name, number of values n (-1:
    !> not used by this run, -2: past the last entry) and flags (1: integer
    !> values, 2: a size that may change during a run).
    subroutine checkpoint_query(handle, k, name, n, flags, stat, errmsg)
        integer(c_int), intent(in) :: handle, k
        character(len=32), intent(out) :: name
        integer(c_int), intent(out) :: n, flags
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        real(wp) :: none(0)
        integer(ip) :: nn, fl, st
        errmsg = ''
        name = ''
        n = 0
        flags = 0
        if (.not. valid(handle, stat, errmsg)) return
        nn = 0
        call ckpt_visit(slots(handle)%sim, int(k, ip), CK_QUERY, name, nn, fl, &
                        none, st, errmsg)
        n = nn
        flags = fl
        stat = st
    end subroutine checkpoint_query

    !> The n values of checkpoint entry k (n from checkpoint_query).
    subroutine checkpoint_get(handle, k, n, values, stat, errmsg)
        integer(c_int), intent(in) :: handle, k, n
        real(c_double), intent(out) :: values(n)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        character(len=32) :: name
        integer(ip) :: nn, fl, st
        real(wp) :: buf(n)   ! (the core's kind, which may be single)
        errmsg = ''
        values = 0
        if (.not. valid(handle, stat, errmsg)) return
        nn = n
        buf = 0
        call ckpt_visit(slots(handle)%sim, int(k, ip), CK_GET, name, nn, fl, &
                        buf, st, errmsg)
        values = buf
        stat = st
        if (stat == SPH_OK .and. nn /= n) call set_error(stat, errmsg, &
            SPH_VALUE_ERROR, 'checkpoint entry "'//trim(name)//'" changed size')
    end subroutine checkpoint_get

    !> Set checkpoint entry k from n values; on an initialised simulation.
    subroutine checkpoint_put(handle, k, n, values, stat, errmsg)
        integer(c_int), intent(in) :: handle, k, n
        real(c_double), intent(in) :: values(n)
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        character(len=32) :: name
        real(wp) :: buf(n)
        integer(ip) :: nn, fl, st
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        if (.not. slots(handle)%sim%initialised) then
            call set_error(stat, errmsg, SPH_STATE_ERROR, 'initialise must '// &
                           'be called before a checkpoint is restored')
            return
        end if
        buf = values
        nn = n
        call ckpt_visit(slots(handle)%sim, int(k, ip), CK_PUT, name, nn, fl, &
                        buf, st, errmsg)
        stat = st
    end subroutine checkpoint_put

    !> The original's restart (i_restartRun = 1, 3), after set_state with
    !> the PART file's particles: clock from RESTART (itime, time, ngrab,
    !> dt; itime as a real, exact below 2**53), ngrab_det DETPART files so
    !> far, the history reset as the original does.
    subroutine restart_from_output(handle, itime, time, ngrab, dt, ngrab_det, &
                                   stat, errmsg)
        integer(c_int), intent(in) :: handle, ngrab, ngrab_det
        real(c_double), intent(in) :: itime, time, dt
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        integer(ip) :: st
        errmsg = ''
        if (.not. valid(handle, stat, errmsg)) return
        if (.not. slots(handle)%sim%initialised) then
            call set_error(stat, errmsg, SPH_STATE_ERROR, 'initialise must '// &
                           'be called before restarting')
            return
        end if
        call resume_from_output(slots(handle)%sim, nint(itime, i8), &
                                real(time, wp), int(ngrab, ip), real(dt, wp), &
                                int(ngrab_det, ip), st, errmsg)
        slots(handle)%sim%work%list_ok = .false.
        stat = st
    end subroutine restart_from_output
end module api
