!> Moving objects with prescribed motion: gates, wavemaker paddles and the
!> sliding (Raichlen) wedge.
!>
!> A gate is a range of moving boundary particles that, from time t0,
!> moves at a constant velocity (SPHysics2D `movingGate`).  Its particles
!> stop at the top of the initial domain.  Unlike the original, a stopped
!> particle also gets zero velocity: the original kept reporting the gate
!> speed for particles that no longer moved, which then acted on the fluid
!> through viscosity and continuity.
!>
!> Paddles (SPHysics2D `movingPaddle`): 1 piston x = x0 + A sin(w t) (with
!> several frequencies blended by tanh ramps around their start times), 2
!> piston-flap hinged flap_length below the bed, x = xc + (1 + (z - d)/
!> (d + l)) S/2 cos(w t), 3 piston following a table of (t, x, u).  The
!> wedge (`movingWedge`) slides down its slope along a table of (t, x).
module moving_boundaries
    use kinds, only: wp, ip
    use particles, only: particles_t
    implicit none
    private
    public :: gate_t, move_gates, paddle_t, move_paddle, wedge_t, move_wedge

    real(wp), parameter :: pi = 3.141592653589793238_wp

    !> A wavemaker paddle: particles first..last.
    type :: paddle_t
        integer(ip) :: kind = 0             !< 1 piston, 2 flap, 3 table
        integer(ip) :: first = 1, last = 0
        real(wp) :: xc = 0                  !< X_PaddleCentre (flap)
        real(wp) :: swl = 0                 !< paddle_SWL
        real(wp) :: flap_length = 0         !< hinge depth below the bed
        real(wp) :: stroke = 0
        !> per frequency: amplitude, period, start time (piston)
        real(wp), allocatable :: amp(:), period(:), t_start(:)
        real(wp), allocatable :: x_ini(:)   !< initial x of each particle
        real(wp), allocatable :: tab_t(:), tab_x(:), tab_u(:)   !< kind 3
        integer(ip) :: ind = 1              !< current frequency (piston)
    end type paddle_t

    !> The sliding wedge: particles first..last.
    type :: wedge_t
        integer(ip) :: first = 1, last = 0
        real(wp) :: slope = 0               !< dz/dx of its path
        real(wp), allocatable :: x_ini(:), z_ini(:)
        real(wp), allocatable :: tab_t(:), tab_x(:)   !< distance slid
    end type wedge_t

    type :: gate_t
        integer(ip) :: first = 1, last = 0   !< particle index range
        real(wp) :: vx = 0, vz = 0           !< velocity once released
        real(wp) :: t0 = 0                   !< release time
    end type gate_t

contains

    !> Advance every released gate by dt; z is capped at zmax.
    pure subroutine move_gates(pt, gates, time, dt, zmax)
        type(particles_t), intent(inout) :: pt
        type(gate_t), intent(in) :: gates(:)
        real(wp), intent(in) :: time, dt, zmax
        integer(ip) :: k, i
        real(wp) :: znew
        do k = 1, size(gates)
            if (time < gates(k)%t0) cycle
            do i = gates(k)%first, gates(k)%last
                if (pt%z(i) >= zmax .and. gates(k)%vz >= 0) then
                    pt%u(i) = 0; pt%w(i) = 0     ! parked at the top
                    cycle
                end if
                znew = pt%z(i) + gates(k)%vz * dt
                pt%x(i) = pt%x(i) + gates(k)%vx * dt
                if (znew >= zmax) then
                    pt%z(i) = zmax
                    pt%u(i) = 0; pt%w(i) = 0
                else
                    pt%z(i) = znew
                    pt%u(i) = gates(k)%vx; pt%w(i) = gates(k)%vz
                end if
            end do
        end do
    end subroutine move_gates

    !> Put the paddle where it is at time t (and its particles' velocity).
    pure subroutine move_paddle(pt, pd, t)
        type(particles_t), intent(inout) :: pt
        type(paddle_t), intent(inout) :: pd
        real(wp), intent(in) :: t
        integer(ip) :: i, k, n, a, b
        real(wp) :: w, zf, f, tm
        select case (pd%kind)
        case (1)
            n = size(pd%amp)
            if (n == 1) then
                w = 2 * pi / pd%period(1)
                do i = pd%first, pd%last
                    pt%x(i) = pd%x_ini(i - pd%first + 1) + pd%amp(1) * sin(w * t)
                    pt%u(i) = w * pd%amp(1) * cos(w * t)
                end do
            else
                ! blend frequency a into b around the midpoint of their
                ! start times (the original starts at a frequency 0 whose
                ! period is zero; here the first frequency is the start)
                if (pd%ind < n) then
                    if (t > 0.5_wp * (pd%t_start(pd%ind) &
                                      + pd%t_start(pd%ind + 1))) pd%ind = pd%ind + 1
                end if
                a = pd%ind; b = min(pd%ind + 1, n)
                tm = t - pd%t_start(a)
                do i = pd%first, pd%last
                    pt%x(i) = pd%x_ini(i - pd%first + 1) + 0.5_wp * ( &
                              pd%amp(a) * (1 - tanh(tm)) &
                              * sin(2 * pi * tm / pd%period(a)) &
                              + pd%amp(b) * (1 + tanh(tm)) &
                              * sin(2 * pi * (t - pd%t_start(b)) / pd%period(b)))
                    pt%u(i) = 0.5_wp * 2 * pi * ( &
                              pd%amp(a) / pd%period(a) * (1 - tanh(tm)) &
                              * cos(2 * pi * tm / pd%period(a)) &
                              + pd%amp(b) / pd%period(b) * (1 + tanh(tm)) &
                              * cos(2 * pi * (t - pd%t_start(b)) / pd%period(b)))
                end do
            end if
        case (2)
            w = 2 * pi / pd%period(1)
            do i = pd%first, pd%last
                zf = 1 + (pt%z(i) - pd%swl) / (pd%swl + pd%flap_length)
                pt%x(i) = pd%xc + zf * 0.5_wp * pd%stroke * cos(w * t)
                pt%u(i) = -w * zf * 0.5_wp * pd%stroke * sin(w * t)
            end do
        case (3)
            ! the last interval of the table that holds t, as the original's
            ! lookup (which visits every row): FocusWavePaddle.dat (Case7)
            ! is two tables end to end, 0-20 s every 0.05 s and then again
            ! from 0.40 s every 0.002 s (times printed to 0.01 s), so from
            ! t = 0.40 s the paddle follows the second one, with a jump of
            ! 6.4 mm there, as in the original's run
            do k = size(pd%tab_t), 2, -1
                if (t > pd%tab_t(k - 1) .and. t <= pd%tab_t(k)) then
                    f = (t - pd%tab_t(k - 1)) / (pd%tab_t(k) - pd%tab_t(k - 1))
                    pt%x(pd%first:pd%last) = pd%tab_x(k - 1) &
                        + f * (pd%tab_x(k) - pd%tab_x(k - 1))
                    pt%u(pd%first:pd%last) = pd%tab_u(k - 1) &
                        + f * (pd%tab_u(k) - pd%tab_u(k - 1))
                    exit
                end if
            end do
        end select
    end subroutine move_paddle

    !> Put the wedge where its table says at time t; velocities are the
    !> displacement over dt, as the original.
    pure subroutine move_wedge(pt, wg, t, dt)
        type(particles_t), intent(inout) :: pt
        type(wedge_t), intent(in) :: wg
        real(wp), intent(in) :: t, dt
        integer(ip) :: k, i, m
        real(wp) :: f, xo, zo
        ! the last interval that holds t, as the paddle's table
        do k = size(wg%tab_t), 2, -1
            if (t > wg%tab_t(k - 1) .and. t <= wg%tab_t(k)) then
                f = (t - wg%tab_t(k - 1)) / (wg%tab_t(k) - wg%tab_t(k - 1))
                do i = wg%first, wg%last
                    m = i - wg%first + 1
                    xo = pt%x(i); zo = pt%z(i)
                    pt%x(i) = wg%x_ini(m) - wg%tab_x(k - 1) &
                              - f * (wg%tab_x(k) - wg%tab_x(k - 1))
                    pt%z(i) = wg%z_ini(m) - (wg%x_ini(m) - pt%x(i)) * wg%slope
                    pt%u(i) = (pt%x(i) - xo) / dt
                    pt%w(i) = (pt%z(i) - zo) / dt
                end do
                exit
            end if
        end do
    end subroutine move_wedge
end module moving_boundaries
