!> Domain limits and the particles that leave them.
!>
!> The limits are those of SPHysics2D: the extent of the boundary
!> particles in x and the bottom in z, fixed at the start.  A fluid
!> particle found beyond them is taken out of the computation: it is
!> flagged, stops where it was found, and is logged.  (The original moved
!> it to a parking place or, when caught mid-step, back to where the step
!> began; both are artefacts.)
module boundaries
    use kinds, only: wp, ip
    use particles, only: particles_t
    implicit none
    private
    public :: domain_t, lost_log_t, domain_init, check_limits, LOST_LOG_CAP

    integer(ip), parameter :: LOST_LOG_CAP = 1000

    type :: domain_t
        real(wp) :: xmin = 0, xmax = 0, zmin = 0   !< container limits
        real(wp) :: zmax_ini = 0   !< top of the initial domain (+0.1 h)
    end type domain_t

    !> The particles lost so far, with where and when (first ones kept).
    type :: lost_log_t
        integer(ip) :: count = 0
        integer(ip) :: logged = 0          !< entries returned to Python
        integer(ip) :: index(LOST_LOG_CAP) = 0
        real(wp) :: time(LOST_LOG_CAP) = 0, x(LOST_LOG_CAP) = 0, &
                    z(LOST_LOG_CAP) = 0
    end type lost_log_t

contains

    !> Limits from the boundary particles, top from all particles.
    pure subroutine domain_init(pt, h, d)
        type(particles_t), intent(in) :: pt
        real(wp), intent(in) :: h
        type(domain_t), intent(out) :: d
        if (pt%nb > 0) then
            d%xmin = minval(pt%x(1:pt%nb))
            d%xmax = maxval(pt%x(1:pt%nb))
            d%zmin = minval(pt%z(1:pt%nb))
        else
            d%xmin = -huge(1.0_wp); d%xmax = huge(1.0_wp)
            d%zmin = -huge(1.0_wp)
        end if
        d%zmax_ini = maxval(pt%z) + 0.1_wp * h
    end subroutine domain_init

    !> Take out the fluid particles beyond the limits; x0, z0 are the
    !> positions the step integrates from, reset so that they stay put.
    pure subroutine check_limits(pt, d, time, x0, z0, u0, w0, log)
        type(particles_t), intent(inout) :: pt
        type(domain_t), intent(in) :: d
        real(wp), intent(in) :: time
        real(wp), intent(inout) :: x0(:), z0(:), u0(:), w0(:)
        type(lost_log_t), intent(inout) :: log
        integer(ip) :: i
        do i = pt%nb + 1, pt%np
            if (pt%iflag(i) /= 1) cycle
            if (pt%x(i) > d%xmax .or. pt%x(i) < d%xmin .or. &
                pt%z(i) < d%zmin) then
                pt%iflag(i) = 0
                pt%u(i) = 0; pt%w(i) = 0
                u0(i) = 0; w0(i) = 0
                x0(i) = pt%x(i); z0(i) = pt%z(i)
                log%count = log%count + 1
                if (log%count <= LOST_LOG_CAP) then
                    log%index(log%count) = i
                    log%time(log%count) = time
                    log%x(log%count) = pt%x(i)
                    log%z(log%count) = pt%z(i)
                end if
            end if
        end do
    end subroutine check_limits
end module boundaries
