!> Moving objects with prescribed motion: gates.
!>
!> A gate is a range of moving boundary particles that, from time t0,
!> moves at a constant velocity (SPHysics2D `movingGate`).  Its particles
!> stop at the top of the initial domain.  Unlike the original, a stopped
!> particle also gets zero velocity: the original kept reporting the gate
!> speed for particles that no longer moved, which then acted on the fluid
!> through viscosity and continuity.
module bodies
    use kinds, only: wp, ip
    use particles, only: particles_t
    implicit none
    private
    public :: gate_t, move_gates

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
end module bodies
