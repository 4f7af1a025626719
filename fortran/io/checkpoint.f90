!> Checkpoint and restart: every value a run carries from one step to the
!> next, exchanged with Python by name, and the original's restart.
!>
!> A run continues bit for bit from a checkpoint when the checkpoint holds
!> everything the stepping reads before it writes it.  That is, besides the
!> particle state: the copies the schemes take at the start of a step, the
!> rates of the last evaluation (the multi-phase concentration is lagged one
!> evaluation), Verlet's state one step back and its step counter, Beeman's
!> rates of the last two steps, the lagged SPS stress and granular
!> viscosity, the wall normals (a wedge's stay those of its initial
!> position), the domain limits (taken from the initial state), the
!> paddles' and wedges' initial positions and the piston's current
!> frequency, the Riemann solvers' volumes, Vila's conserved quantities and
!> the lagged TVD gradients, the floating bodies' motion and the offsets of
!> their particles, the log of lost particles, and every clock and
!> counter (dt and
!> its criteria, step, output and DBC counters, the energy and detail
!> clocks, where `advance` resumes, the energy guard's reference).
!>
!> The sweep's pair list is kept between evaluations until a particle has
!> moved by half its skin, and the order of each particle's sums follows
!> it: the checkpoint holds the positions it was made at, and a restart
!> makes it again from them (`remake_pair_list`).
!>
!> Not in it, because it is rebuilt or comes from the case: the cell grids
!> and the sweep's other work arrays (a stable counting sort at every
!> new list), the options and the constants derived from them, the phases,
!> wall links, backpressure, gates and the paddle and wedge tables.
!>
!> The entries are listed once, in `ckpt_visit`.  An array or counter that
!> a new feature carries between steps must be added there, or restarts
!> stop being exact (tests/test_restart.py runs every scheme both ways).
!> This is a module of its own, beside `time_schemes`, so that the stepping
!> code stays as it is.
!>
!> `resume_from_output` is the original's restart instead (SPHysics2D
!> i_restartRun = 1, 3): the state read back from a PART file, the clock
!> from RESTART, and the history reset as the original's reader resets it.
module checkpoint
    use kinds, only: wp, ip, i8
    use status, only: SPH_OK, SPH_VALUE_ERROR, SPH_STATE_ERROR, set_error
    use config, only: BC_REPULSIVE
    use simulation, only: simulation_t
    use time_schemes, only: update_eos, riemann_reset
    use boundaries, only: update_normals
    use sweep, only: pair_list_kept, pair_list_positions
    implicit none
    private
    public :: ckpt_visit, resume_from_output, CK_QUERY, CK_GET, CK_PUT, &
              CK_INTEGER, CK_RESIZABLE, CK_ABSENT, CK_END

    !> What `ckpt_visit` does with entry k.
    integer(ip), parameter :: CK_QUERY = 0   !< its name, size and flags
    integer(ip), parameter :: CK_GET = 1     !< copy its values out
    integer(ip), parameter :: CK_PUT = 2     !< copy values in
    !> Flags of an entry (added): integer values; a size that may change
    !> during a run.
    integer(ip), parameter :: CK_INTEGER = 1, CK_RESIZABLE = 2
    !> Sizes returned for an entry this run does not allocate, and past the
    !> last entry.
    integer(ip), parameter :: CK_ABSENT = -1, CK_END = -2

contains

    !> Entry k of the checkpoint (k = 1, 2, ... until n = CK_END).
    !>
    !> CK_QUERY: `name`, `n` (values; CK_ABSENT if this run does not
    !> allocate it) and `flags`.  CK_GET: also the values in buf(1:n).
    !> CK_PUT: n values from buf(1:n) (the size must match unless the entry
    !> is resizable).  Integers travel as reals (exact below 2**53).
    subroutine ckpt_visit(sim, k, mode, name, n, flags, buf, stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        integer(ip), intent(in) :: k, mode
        character(len=*), intent(out) :: name
        integer(ip), intent(inout) :: n
        integer(ip), intent(out) :: flags
        real(wp), intent(inout) :: buf(:)
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: nin, j, m, nj
        real(wp), allocatable :: tmp(:)
        stat = SPH_OK
        flags = 0
        name = ''
        nin = n
        allocate (tmp(0))
        if (mode == CK_PUT .and. nin > size(buf)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'checkpoint: more values than the buffer holds')
            return
        end if
        select case (k)
        ! -- particles --
        case (1); call reals('x', sim%pt%x)
        case (2); call reals('z', sim%pt%z)
        case (3); call reals('u', sim%pt%u)
        case (4); call reals('w', sim%pt%w)
        case (5); call reals('rho', sim%pt%rho)
        case (6); call reals('p', sim%pt%p)
        case (7); call reals('mass', sim%pt%mass)
        case (8); call reals('te', sim%pt%te)
        case (9); call reals('cs', sim%pt%cs)
        case (10); call ints('iflag', sim%pt%iflag)
        ! -- the schemes' copies and rates --
        case (11); call reals('x0', sim%x0)
        case (12); call reals('z0', sim%z0)
        case (13); call reals('u0', sim%u0)
        case (14); call reals('w0', sim%w0)
        case (15); call reals('rho_old', sim%rho_old)
        case (16); call reals('te0', sim%te0)
        case (17); call reals('xdot', sim%xdot)
        case (18); call reals('zdot', sim%zdot)
        case (19); call reals('udot', sim%udot)
        case (20); call reals('wdot', sim%wdot)
        ! -- Verlet: one step back; Beeman: rates of the last two steps --
        case (21); call reals('um1', sim%um1)
        case (22); call reals('wm1', sim%wm1)
        case (23); call reals('rhom1', sim%rhom1)
        case (24); call reals('tem1', sim%tem1)
        case (25); call reals('udotm1', sim%udotm1)
        case (26); call reals('wdotm1', sim%wdotm1)
        case (27); call reals('rdotm1', sim%rdotm1)
        case (28); call reals('udoto', sim%udoto)
        case (29); call reals('wdoto', sim%wdoto)
        case (30); call reals('rdoto', sim%rdoto)
        ! -- rates of the last evaluation --
        case (31); call reals('ax', sim%rates%ax)
        case (32); call reals('az', sim%rates%az)
        case (33); call reals('ar', sim%rates%ar)
        case (34); call reals('ux', sim%rates%ux)
        case (35); call reals('wx', sim%rates%wx)
        case (36); call reals('ate', sim%rates%ate)
        case (37); call reals('dudx', sim%rates%dudx)
        case (38); call reals('dudz', sim%rates%dudz)
        case (39); call reals('dwdx', sim%rates%dwdx)
        case (40); call reals('dwdz', sim%rates%dwdz)
        case (41); call reals('conc', sim%rates%conc, .true.)
        case (42); call reals('swab', sim%rates%swab, .true.)
        case (43); call reals('vort', sim%rates%vort, .true.)
        case (44); call real_scalar('visc_dt', sim%rates%visc_dt)
        ! -- lagged physics --
        case (45)
            name = 'tau'
            if (.not. allocated(sim%tau)) then
                call absent()
            else
                tmp = reshape(sim%tau, [size(sim%tau)])
                call values(tmp)
                if (mode == CK_PUT .and. stat == SPH_OK) &
                    sim%tau = reshape(tmp, shape(sim%tau))
            end if
        case (46); call reals('eta', sim%eta)
        ! -- wall normals (repulsive boundaries) --
        case (47); call reals('wall_xn', sim%wall%xn)
        case (48); call reals('wall_zn', sim%wall%zn)
        case (49); call reals('wall_xt', sim%wall%xt)
        case (50); call reals('wall_zt', sim%wall%zt)
        case (51); call reals('wall_delta_back', sim%wall%delta_back)
        case (52); call reals('wall_delta_fwd', sim%wall%delta_fwd)
        ! -- domain limits, fixed from the initial state --
        case (53)
            name = 'domain'
            tmp = [sim%domain%xmin, sim%domain%xmax, sim%domain%zmin, &
                   sim%domain%zmax_ini, sim%domain%length_x]
            call values(tmp)
            if (mode == CK_PUT .and. stat == SPH_OK) then
                sim%domain%xmin = tmp(1); sim%domain%xmax = tmp(2)
                sim%domain%zmin = tmp(3); sim%domain%zmax_ini = tmp(4)
                sim%domain%length_x = tmp(5)
            end if
        ! -- moving objects --
        case (54)
            name = 'paddle_ind'
            flags = CK_INTEGER
            tmp = [(real(sim%paddles(j)%ind, wp), j = 1, size(sim%paddles))]
            call values(tmp)
            if (mode == CK_PUT .and. stat == SPH_OK) then
                do j = 1, size(sim%paddles)
                    sim%paddles(j)%ind = nint(tmp(j), ip)
                end do
            end if
        case (55)
            name = 'paddle_x_ini'
            tmp = [(sim%paddles(j)%x_ini, j = 1, size(sim%paddles))]
            call values(tmp)
            if (mode == CK_PUT .and. stat == SPH_OK) then
                m = 0
                do j = 1, size(sim%paddles)
                    nj = size(sim%paddles(j)%x_ini)
                    sim%paddles(j)%x_ini = tmp(m + 1:m + nj)
                    m = m + nj
                end do
            end if
        case (56, 57)
            name = merge('wedge_x_ini', 'wedge_z_ini', k == 56)
            if (k == 56) then
                tmp = [(sim%wedges(j)%x_ini, j = 1, size(sim%wedges))]
            else
                tmp = [(sim%wedges(j)%z_ini, j = 1, size(sim%wedges))]
            end if
            call values(tmp)
            if (mode == CK_PUT .and. stat == SPH_OK) then
                m = 0
                do j = 1, size(sim%wedges)
                    nj = size(sim%wedges(j)%x_ini)
                    if (k == 56) then
                        sim%wedges(j)%x_ini = tmp(m + 1:m + nj)
                    else
                        sim%wedges(j)%z_ini = tmp(m + 1:m + nj)
                    end if
                    m = m + nj
                end do
            end if
        ! -- lost particles --
        case (58); call int_scalar('lost_count', sim%lost%count)
        case (59); call int_scalar('lost_logged', sim%lost%logged)
        case (60); call ints('lost_index', sim%lost%index)
        case (61); call fixed_reals('lost_time', sim%lost%time)
        case (62); call fixed_reals('lost_x', sim%lost%x)
        case (63); call fixed_reals('lost_z', sim%lost%z)
        ! -- clock and counters --
        case (64); call real_scalar('time', sim%time)
        case (65); call real_scalar('dt', sim%dt)
        case (66); call real_scalar('dt_1', sim%dt_1)
        case (67); call real_scalar('dt_2', sim%dt_2)
        case (68); call real_scalar('dt_new', sim%dt_new)
        case (69); call real_scalar('dt_visc', sim%dt_visc)
        case (70); call real_scalar('eta_peak', sim%eta_peak)
        case (71); call real_scalar('e_datum', sim%e_datum)
        case (72); call real_scalar('e_initial', sim%e_initial)
        case (73); call long_scalar('capped', sim%capped)
        case (74); call long_scalar('itime', sim%itime)
        case (75); call int_scalar('ngrab', sim%ngrab)
        case (76); call int_scalar('ngrab_det', sim%ngrab_det)
        case (77); call real_scalar('grab_e', sim%grab_e)
        case (78); call real_scalar('tdetail', sim%tdetail)
        case (79); call int_scalar('nstep_dbc', sim%nstep_dbc)
        case (80); call int_scalar('nstep_verlet', sim%nstep_verlet)
        case (81); call int_scalar('resume_at', sim%resume_at)
        case (82)
            name = 'output_step'
            flags = CK_INTEGER
            tmp = [merge(1.0_wp, 0.0_wp, sim%output_step)]
            call values(tmp)
            if (mode == CK_PUT .and. stat == SPH_OK) &
                sim%output_step = tmp(1) /= 0
        ! -- Riemann solvers: volumes, Vila's conserved quantities, the
        !    lagged gradients of the TVD reconstruction --
        case (83); call reals('riemann_vol', sim%vol)
        case (84); call reals('vila_mass', sim%vmass)
        case (85); call reals('vila_momentum_x', sim%vmx)
        case (86); call reals('vila_momentum_z', sim%vmz)
        case (87); call reals('vila_energy', sim%ven)
        case (88); call reals('vila_energy_density', sim%etot)
        case (89)
            name = 'riemann_slopes'
            if (.not. allocated(sim%slopes_lag)) then
                call absent()
            else
                tmp = reshape(sim%slopes_lag, [size(sim%slopes_lag)])
                call values(tmp)
                if (mode == CK_PUT .and. stat == SPH_OK) &
                    sim%slopes_lag = reshape(tmp, shape(sim%slopes_lag))
            end if
        ! -- floating bodies: the motion of each body and what its friction
        !    carries to the next evaluation; the particles' offsets --
        case (90)
            name = 'bodies'
            if (.not. allocated(sim%bodies%body)) then
                call absent()
            else
                associate (bd => sim%bodies%body)
                    tmp = [(bd(j)%xc, bd(j)%zc, bd(j)%u, bd(j)%w, bd(j)%omega, &
                            bd(j)%udot, bd(j)%wdot, bd(j)%omegadot, &
                            bd(j)%fx_friction, bd(j)%fz_friction, &
                            real(bd(j)%n_friction, wp), bd(j)%fx_rest, &
                            bd(j)%fz_rest, j = 1, size(bd))]
                    call values(tmp)
                    if (mode == CK_PUT .and. stat == SPH_OK) then
                        do j = 1, size(bd)
                            m = 13 * (j - 1)
                            bd(j)%xc = tmp(m + 1); bd(j)%zc = tmp(m + 2)
                            bd(j)%u = tmp(m + 3); bd(j)%w = tmp(m + 4)
                            bd(j)%omega = tmp(m + 5); bd(j)%udot = tmp(m + 6)
                            bd(j)%wdot = tmp(m + 7)
                            bd(j)%omegadot = tmp(m + 8)
                            bd(j)%fx_friction = tmp(m + 9)
                            bd(j)%fz_friction = tmp(m + 10)
                            bd(j)%n_friction = nint(tmp(m + 11))
                            bd(j)%fx_rest = tmp(m + 12)
                            bd(j)%fz_rest = tmp(m + 13)
                        end do
                    end if
                end associate
            end if
        case (91); call reals('body_xr', sim%bodies%xr)
        case (92); call reals('body_zr', sim%bodies%zr)
        case (93)
            ! granular_form 2: eta grad v^T / rho^2, lagged as tau
            name = 'btr'
            if (.not. allocated(sim%btr)) then
                call absent()
            else
                tmp = reshape(sim%btr, [size(sim%btr)])
                call values(tmp)
                if (mode == CK_PUT .and. stat == SPH_OK) &
                    sim%btr = reshape(tmp, shape(sim%btr))
            end if
        case (94); call reals('gamma_dot', sim%gam)
        case (95)
            ! the implicit viscous solve's last corrections (its first guess)
            name = 'viscous_correction'
            if (.not. allocated(sim%vcorr)) then
                call absent()
            else
                tmp = reshape(sim%vcorr, [size(sim%vcorr)])
                call values(tmp)
                if (mode == CK_PUT .and. stat == SPH_OK) &
                    sim%vcorr = reshape(tmp, shape(sim%vcorr))
            end if
        ! -- the sweep's pair list (`compute_rates`): whether the next
        !    evaluation may take its pairs from it, and the positions it was
        !    made at, from which a restart makes it again --
        case (96)
            name = 'pair_list_made'
            flags = CK_INTEGER
            if (.not. pair_list_kept(sim%cfg%fp, sim%work)) then
                call absent()
            else
                tmp = [merge(1.0_wp, 0.0_wp, sim%work%list_ok)]
                call values(tmp)
                if (mode == CK_PUT .and. stat == SPH_OK) then
                    sim%pair_list_restored = tmp(1) /= 0
                    sim%work%list_ok = .false.
                end if
            end if
        case (97)
            name = 'pair_list_at'
            if (.not. pair_list_kept(sim%cfg%fp, sim%work)) then
                call absent()
            else
                deallocate (tmp)
                allocate (tmp(2 * sim%pt%np))
                call pair_list_positions(sim%work, sim%pt%np, tmp)
                call values(tmp)
                if (mode == CK_PUT .and. stat == SPH_OK) sim%pair_list_at = tmp
            end if
        case default
            n = CK_END
        end select

    contains

        !> An allocatable real array (absent when not allocated).
        subroutine reals(label, a, resizable)
            character(len=*), intent(in) :: label
            real(wp), allocatable, intent(inout) :: a(:)
            logical, intent(in), optional :: resizable
            name = label
            if (present(resizable)) then
                if (resizable) flags = CK_RESIZABLE
            end if
            if (.not. allocated(a)) then
                call absent()
                return
            end if
            if (mode == CK_PUT .and. flags == CK_RESIZABLE .and. &
                size(a) /= nin) then
                deallocate (a)
                allocate (a(nin))
            end if
            call values(a)
        end subroutine reals

        subroutine fixed_reals(label, a)
            character(len=*), intent(in) :: label
            real(wp), intent(inout) :: a(:)
            name = label
            call values(a)
        end subroutine fixed_reals

        subroutine ints(label, a)
            character(len=*), intent(in) :: label
            integer(ip), intent(inout) :: a(:)
            name = label
            flags = CK_INTEGER
            tmp = real(a, wp)
            call values(tmp)
            if (mode == CK_PUT .and. stat == SPH_OK) a = nint(tmp, ip)
        end subroutine ints

        subroutine real_scalar(label, v)
            character(len=*), intent(in) :: label
            real(wp), intent(inout) :: v
            name = label
            tmp = [v]
            call values(tmp)
            if (mode == CK_PUT .and. stat == SPH_OK) v = tmp(1)
        end subroutine real_scalar

        subroutine int_scalar(label, v)
            character(len=*), intent(in) :: label
            integer(ip), intent(inout) :: v
            name = label
            flags = CK_INTEGER
            tmp = [real(v, wp)]
            call values(tmp)
            if (mode == CK_PUT .and. stat == SPH_OK) v = nint(tmp(1), ip)
        end subroutine int_scalar

        subroutine long_scalar(label, v)
            character(len=*), intent(in) :: label
            integer(i8), intent(inout) :: v
            name = label
            flags = CK_INTEGER
            tmp = [real(v, wp)]
            call values(tmp)
            if (mode == CK_PUT .and. stat == SPH_OK) v = nint(tmp(1), i8)
        end subroutine long_scalar

        subroutine absent()
            if (mode == CK_PUT) then
                call set_error(stat, errmsg, SPH_STATE_ERROR, 'checkpoint '// &
                               'entry "'//trim(name)//'" is not used by this run')
                return
            end if
            n = CK_ABSENT
        end subroutine absent

        !> The values of a present entry: size, copy out or copy in.
        subroutine values(a)
            real(wp), intent(inout) :: a(:)
            character(len=160) :: buf_msg
            select case (mode)
            case (CK_QUERY)
                n = size(a)
            case (CK_GET)
                n = size(a)
                if (n > size(buf)) then
                    call set_error(stat, errmsg, SPH_VALUE_ERROR, 'checkpoint'// &
                                   ': the buffer is too small for "'// &
                                   trim(name)//'"')
                    return
                end if
                buf(1:n) = a
            case (CK_PUT)
                if (nin /= size(a)) then
                    write (buf_msg, '(a,a,a,i0,a,i0)') 'checkpoint entry "', &
                        trim(name), '" has ', nin, ' values; this run has ', &
                        size(a)
                    call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf_msg))
                    return
                end if
                a = buf(1:nin)
            end select
        end subroutine values
    end subroutine ckpt_visit

    !> Resume as SPHysics2D's reader does after a restart (i_restartRun
    !> 1, 3), on a simulation initialised from its case whose particle
    !> state has just been set from the PART file: p and cs from the
    !> equation of state, the clock from RESTART (itime, time, ngrab, dt),
    !> and what the files do not hold reset as the original resets it:
    !> the scheme's history (Verlet's "one step back" is the state read,
    !> Beeman's earlier rates and the SPS stress zero), the energy and
    !> detail clocks, the lost-particle log; the wall normals recomputed
    !> from the positions read.  Unlike the original, the DBC and Verlet
    !> step counters are those of an uninterrupted run (the step count
    !> modulo their periods), and `advance` starts with the filter and
    !> energy bookkeeping of the restart step (the original skips them).
    !> `ngrab_det`: DETPART files already written.
    subroutine resume_from_output(sim, itime, time, ngrab, dt, ngrab_det, &
                                  stat, errmsg)
        type(simulation_t), intent(inout) :: sim
        integer(i8), intent(in) :: itime
        real(wp), intent(in) :: time, dt
        integer(ip), intent(in) :: ngrab, ngrab_det
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: j
        stat = SPH_OK
        if (allocated(sim%eta) .or. allocated(sim%phase)) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'the restart from '// &
                           'PART files is for SPHysics case files; granular '// &
                           'and multi-phase scenes restart from a checkpoint')
            return
        end if
        if (.not. (dt > 0) .or. itime < 0 .or. ngrab < 0) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, 'restart: the '// &
                           'step count, output index and dt must be positive')
            return
        end if
        call update_eos(sim, 1_ip, sim%pt%np)
        sim%x0 = sim%pt%x; sim%z0 = sim%pt%z
        sim%u0 = sim%pt%u; sim%w0 = sim%pt%w
        sim%rho_old = sim%pt%rho; sim%te0 = sim%pt%te
        sim%xdot = 0; sim%zdot = 0; sim%udot = 0; sim%wdot = 0
        if (allocated(sim%udotm1)) then
            sim%udotm1 = 0; sim%wdotm1 = 0; sim%rdotm1 = 0
            sim%udoto = 0; sim%wdoto = 0; sim%rdoto = 0
        end if
        if (allocated(sim%tau)) sim%tau = 0
        if (allocated(sim%btr)) sim%btr = 0
        if (allocated(sim%vcorr)) sim%vcorr = 0
        call riemann_reset(sim)
        sim%rates%ax = 0; sim%rates%az = 0; sim%rates%ar = 0
        sim%rates%ux = 0; sim%rates%wx = 0; sim%rates%ate = 0
        ! the step counters of the DBC update and of Verlet's Euler step are
        ! the step count modulo their periods in an uninterrupted run (the
        ! original restarts them from zero, which shifts both schedules)
        sim%nstep_verlet = int(mod(itime, int(sim%cfg%ndt_verlet, i8)), ip)
        sim%nstep_dbc = int(mod(itime, int(max(sim%cfg%ndt_dbc, 1_ip), i8)), ip)
        if (sim%cfg%bc == BC_REPULSIVE) then
            call update_normals(sim%pt, sim%links, sim%cfg%h, sim%wall, 1_ip, &
                                sim%pt%nb)
        end if
        ! the piston's current frequency at this time (see bodies)
        do j = 1, size(sim%paddles)
            associate (pd => sim%paddles(j))
                pd%ind = 1
                if (allocated(pd%t_start)) then
                    do while (pd%ind < size(pd%t_start))
                        if (.not. time > 0.5_wp * (pd%t_start(pd%ind) &
                                                   + pd%t_start(pd%ind + 1))) &
                            exit
                        pd%ind = pd%ind + 1
                    end do
                end if
            end associate
        end do
        sim%lost%count = 0
        sim%lost%logged = 0
        sim%time = time
        sim%dt = dt
        sim%itime = itime
        sim%ngrab = ngrab
        sim%ngrab_det = ngrab_det
        sim%grab_e = 0
        sim%tdetail = 0
        sim%output_step = .false.
        sim%resume_at = 1
    end subroutine resume_from_output
end module checkpoint
