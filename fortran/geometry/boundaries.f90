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
    use sweep, only: wall_t
    implicit none
    private
    public :: domain_t, lost_log_t, domain_init, check_limits, LOST_LOG_CAP, &
              wall_links_t, update_normals

    integer(ip), parameter :: LOST_LOG_CAP = 1000

    type :: domain_t
        real(wp) :: xmin = 0, xmax = 0, zmin = 0   !< container limits
        real(wp) :: zmax_ini = 0   !< top of the initial domain (+0.1 h)
        !> periodic in x over [xmin, xmax), length = xmax - xmin
        logical :: periodic_x = .false.
        real(wp) :: length_x = 0
    end type domain_t

    !> The particles lost so far, with where and when (first ones kept).
    type :: lost_log_t
        integer(ip) :: count = 0
        integer(ip) :: logged = 0          !< entries returned to Python
        integer(ip) :: index(LOST_LOG_CAP) = 0
        real(wp) :: time(LOST_LOG_CAP) = 0, x(LOST_LOG_CAP) = 0, &
                    z(LOST_LOG_CAP) = 0
    end type lost_log_t

    !> Neighbours along the wall of each repulsive boundary particle
    !> (the original's NORMALS.init pointers); a particle that is its own
    !> previous or next neighbour ends a wall.
    type :: wall_links_t
        integer(ip), allocatable :: prev(:), next(:)
    end type wall_links_t

contains

    !> Normals and tangents of boundary particles lo..hi from their wall
    !> neighbours, as SPHysics2D `updateNormals_2D`: the normal is the
    !> tangent (next - previous) turned a quarter to the left; at a wall end
    !> the missing neighbour is mirrored through the particle.
    pure subroutine update_normals(pt, links, h, wall, lo, hi)
        type(particles_t), intent(in) :: pt
        type(wall_links_t), intent(in) :: links
        real(wp), intent(in) :: h
        type(wall_t), intent(inout) :: wall
        integer(ip), intent(in) :: lo, hi
        integer(ip) :: i, ip_, in_
        real(wp) :: xprev, zprev, xnext, znext, dxf, dzf, dxb, dzb, dxn, dzn, &
                    r
        do i = lo, hi
            ip_ = links%prev(i)
            in_ = links%next(i)
            if (i == ip_) then
                xnext = pt%x(in_); znext = pt%z(in_)
                xprev = 2 * pt%x(i) - xnext; zprev = 2 * pt%z(i) - znext
            else if (i == in_) then
                xprev = pt%x(ip_); zprev = pt%z(ip_)
                xnext = 2 * pt%x(i) - xprev; znext = 2 * pt%z(i) - zprev
            else
                xprev = pt%x(ip_); zprev = pt%z(ip_)
                xnext = pt%x(in_); znext = pt%z(in_)
            end if
            dxf = xnext - pt%x(i); dzf = znext - pt%z(i)
            dxb = pt%x(i) - xprev; dzb = pt%z(i) - zprev
            dxn = dxf + dxb
            dzn = dzf + dzb
            r = sqrt(dxn * dxn + dzn * dzn)
            wall%xn(i) = -dzn / r
            wall%zn(i) = dxn / r
            wall%xt(i) = wall%zn(i)
            wall%zt(i) = -wall%xn(i)
            wall%delta_back(i) = sqrt(dxb * dxb + dzb * dzb)
            wall%delta_fwd(i) = sqrt(dxf * dxf + dzf * dzf)
            if (.not. wall%delta_back(i) > 0) wall%delta_back(i) = 1.0e-3_wp * h
            if (.not. wall%delta_fwd(i) > 0) wall%delta_fwd(i) = 1.0e-3_wp * h
        end do
    end subroutine update_normals

    !> Limits from the boundary particles, top from all particles.
    !>
    !> Periodic in x (SPHysics' i_periodicOBs(1)): the period runs from the
    !> first boundary column to one lattice step (`period_gap`, the
    !> original's vnorm_mass dx) past the last one.
    pure subroutine domain_init(pt, h, periodic_x, period_gap, d)
        type(particles_t), intent(in) :: pt
        real(wp), intent(in) :: h, period_gap
        logical, intent(in) :: periodic_x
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
        d%periodic_x = periodic_x
        if (periodic_x) then
            d%xmax = d%xmax + period_gap
            d%length_x = d%xmax - d%xmin
        end if
    end subroutine domain_init

    !> Take out the fluid particles beyond the limits; x0, z0 are the
    !> positions the step integrates from, reset so that they stay put.
    !> In a periodic domain a particle leaving through one end comes back
    !> through the other (x0 moved alike, so that the step stays
    !> consistent; the original wrapped x only, and the corrector then put
    !> the particle back outside until the next step).
    subroutine check_limits(pt, d, time, x0, z0, u0, w0, log)
        type(particles_t), intent(inout) :: pt
        type(domain_t), intent(in) :: d
        real(wp), intent(in) :: time
        real(wp), intent(inout) :: x0(:), z0(:), u0(:), w0(:)
        type(lost_log_t), intent(inout) :: log
        integer(ip) :: i, n_out
        if (d%periodic_x) then
            !$omp parallel do schedule(static)
            do i = pt%nbf + 1, pt%np
                if (pt%iflag(i) /= 1 .or. pt%z(i) < d%zmin) cycle
                if (pt%x(i) >= d%xmax) then
                    pt%x(i) = pt%x(i) - d%length_x
                    x0(i) = x0(i) - d%length_x
                else if (pt%x(i) < d%xmin) then
                    pt%x(i) = pt%x(i) + d%length_x
                    x0(i) = x0(i) + d%length_x
                end if
            end do
        end if
        ! a count on all threads; the particles that left (rare) are then
        ! taken in index order, as the log keeps them
        n_out = 0
        !$omp parallel do schedule(static) reduction(+:n_out)
        do i = pt%nb + 1, pt%np
            if (leaving(i)) n_out = n_out + 1
        end do
        if (n_out == 0) return
        do i = pt%nb + 1, pt%np
            if (leaving(i)) then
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
    contains
        !> Fluid particle i is still in the run and beyond the limits.
        pure logical function leaving(i)
            integer(ip), intent(in) :: i
            leaving = pt%iflag(i) == 1 .and. (pt%x(i) > d%xmax .or. &
                      pt%x(i) < d%xmin .or. pt%z(i) < d%zmin)
        end function leaving
    end subroutine check_limits
end module boundaries
