!> Modified dynamic boundary conditions (mDBC; English et al. 2022,
!> Comp. Part. Mech. 9, doi 10.1007/s40571-021-00403-3).
!>
!> Each wall particle b has a ghost point x_g = x_b + g_b, its mirror
!> across the wall surface into the fluid (`g_b` is twice the distance to
!> the surface along the wall normal; Python finds it from the geometry,
!> `sphysics2d.input.wall_ghosts`; a wall that translates carries it along,
!> one that turns has none).  At the ghost the fluid's density
!> (multi-phase scenes: its pressure, which is continuous across phases
!> where the density is not) and velocity are interpolated with the
!> first-order corrected SPH sum: the 3 by 3 system
!>
!>     sum_j V_j [W, (x_j - x_g) W; grad W, (x_j - x_g) grad W] [f; grad f]
!>         = sum_j V_j f_j [W; grad W]
!>
!> gives f and grad f at x_g, and the wall particle takes
!> f_b = f_g + (x_b - x_g) . grad f_g.  Where the system is near singular
!> (|det| < 1e-3, few neighbours on one side) the Shepard sum f_g stands
!> alone; a ghost with no fluid neighbour leaves the wall at rest
!> density.  The wall never pulls the fluid: its density is at least rho0.
!> Its velocity, for the viscous, continuity and XSPH terms, is the mirror
!> of the ghost's: 2 v_w - v_g (no slip), or v_g with the normal part
!> reversed (free slip).
!>
!> Works on the sweep's sorted arrays, after the gather and before the
!> pair loops (`compute_rates`), so the sweep sees the walls' new state.
!> An evaluation may reuse the grid of an earlier one (with its pair list,
!> `compute_rates`, while no particle has moved by 5 % of h): a fluid
!> particle that crossed a cell edge since can then be missed at the very
!> edge of a ghost's support, where W is next to zero.
module mdbc
    use kinds, only: wp, ip
    use kernels, only: kernel_t, kernel_eval
    use eos, only: eos_t, tait_pressure, tait_sound_speed
    use neighbours, only: cell_grid_t, grid_full_ranges, MAX_FULL_RANGES
    implicit none
    private
    public :: mdbc_walls, MDBC_OFF, MDBC_NOSLIP, MDBC_FREESLIP

    integer(ip), parameter :: MDBC_OFF = 0
    integer(ip), parameter :: MDBC_NOSLIP = 1
    integer(ip), parameter :: MDBC_FREESLIP = 2
    !> below this |det| the corrected system is not trusted (as the paper)
    real(wp), parameter :: DET_MIN = 1.0e-3_wp

contains

    !> The state of every sorted wall particle that has a ghost: density,
    !> pressure (p / rho^2 too), sound speed and velocity, in place; its
    !> density also into rho_wall (by original index, 1..size(ghost, 2)).
    !> ghost(:, i): the vector from wall particle i to its ghost, zero for
    !> a wall particle without one (it keeps its own state).  cap: the most
    !> candidates of one cell's full stencil.
    subroutine mdbc_walls(g, kern, e, mode, by_pressure, cap, x, z, u, w, &
                          rho, p, pr, cs, m, fl, ghost, rho_wall)
        type(cell_grid_t), intent(in) :: g
        type(kernel_t), intent(in) :: kern
        type(eos_t), intent(in) :: e
        integer(ip), intent(in) :: mode, cap
        !> extrapolate the pressure (multi-phase), not the density
        logical, intent(in) :: by_pressure
        real(wp), intent(in) :: x(:), z(:), m(:), fl(:)
        real(wp), intent(inout) :: u(:), w(:), rho(:), p(:), pr(:), cs(:)
        real(wp), intent(in) :: ghost(:, :)
        real(wp), intent(inout) :: rho_wall(:)
        integer(ip) :: s, i, nw
        real(wp) :: state(3)
        ! each thread's candidates of one ghost (heap, not stack: cap grows
        ! with the fullest cell)
        integer(ip), allocatable :: jb(:)
        real(wp), allocatable :: dxb(:), dzb(:), rr2b(:), wb(:), fb(:)
        nw = size(ghost, 2)
        !$omp parallel default(shared) private(s, i, state, jb, dxb, dzb, &
        !$omp& rr2b, wb, fb)
        allocate (jb(cap), dxb(cap), dzb(cap), rr2b(cap), wb(cap), fb(cap))
        !$omp do schedule(dynamic, 64)
        do s = 1, g%n
            i = g%order(s)
            if (i > nw) cycle
            if (ghost(1, i) == 0 .and. ghost(2, i) == 0) cycle
            call ghost_state(g, kern, e, by_pressure, cap, s, ghost(:, i), &
                             x, z, u, w, rho, p, m, fl, jb, dxb, dzb, rr2b, &
                             wb, fb, state)
            ! the wall's velocity from the ghost's (state(2:3))
            call mirror_velocity(mode, ghost(:, i), u(s), w(s), state(2), &
                                 state(3))
            rho(s) = state(1)
            p(s) = tait_pressure(e, state(1))
            pr(s) = p(s) / (state(1) * state(1))
            cs(s) = tait_sound_speed(e, state(1))
            rho_wall(i) = state(1)
        end do
        !$omp end do
        !$omp end parallel
    end subroutine mdbc_walls

    !> Density of wall particle s (sorted) from its ghost, and the fluid
    !> velocity at the ghost: state = [rho_b, u_g, w_g].
    subroutine ghost_state(g, kern, e, by_pressure, cap, s, gv, x, z, u, w, &
                           rho, p, m, fl, jb, dxb, dzb, rr2b, wb, fb, state)
        type(cell_grid_t), intent(in) :: g
        type(kernel_t), intent(in) :: kern
        type(eos_t), intent(in) :: e
        logical, intent(in) :: by_pressure
        integer(ip), intent(in) :: cap, s
        real(wp), intent(in) :: gv(2)
        real(wp), intent(in) :: x(:), z(:), u(:), w(:), rho(:), p(:), m(:), &
                                fl(:)
        integer(ip), intent(out) :: jb(cap)
        real(wp), intent(out) :: dxb(cap), dzb(cap), rr2b(cap), wb(cap), &
                                 fb(cap)
        real(wp), intent(out) :: state(3)
        integer(ip) :: lo(MAX_FULL_RANGES), hi(MAX_FULL_RANGES), nr, t, j, &
                       k, n, ix, iz, c
        real(wp) :: shift(MAX_FULL_RANGES), xg, zg, xs, dx, dz, r2, four_h2
        real(wp) :: a(3, 3), bf(3), bu(3), bw(3), v, gx, gz, det, f, fx, fz, &
                    ug, wg, pb
        xg = x(s) + gv(1)
        zg = z(s) + gv(2)
        ix = int((xg - g%xmin) * g%inv_side_x, ip)
        ix = min(max(ix, 0_ip), g%ncx - 1)
        iz = int((zg - g%zmin) * g%inv_side, ip)
        iz = min(max(iz, 0_ip), g%ncz - 1)
        c = ix + iz * g%ncx + 1
        call grid_full_ranges(g, c, lo, hi, shift, nr)
        four_h2 = kern%four_h2
        n = 0
        do t = 1, nr
            xs = xg - shift(t)
            do j = lo(t), hi(t)
                if (fl(j) < 0.5_wp) cycle
                dx = xs - x(j)
                dz = zg - z(j)
                r2 = dx * dx + dz * dz
                if (r2 < four_h2 .and. n < cap) then
                    n = n + 1
                    jb(n) = j; dxb(n) = dx; dzb(n) = dz; rr2b(n) = r2
                end if
            end do
        end do
        if (n == 0) then
            ! no fluid near: the wall at rest density, moving as it moves
            state = [e%rho0, u(s), w(s)]
            return
        end if
        call kernel_eval(kern, n, rr2b, wb, fb)
        a = 0; bf = 0; bu = 0; bw = 0
        do k = 1, n
            j = jb(k)
            v = m(j) / rho(j)
            ! grad W at the ghost, and x_j - x_g = -(dx, dz)
            gx = fb(k) * dxb(k)
            gz = fb(k) * dzb(k)
            a(1, 1) = a(1, 1) + v * wb(k)
            a(1, 2) = a(1, 2) - v * dxb(k) * wb(k)
            a(1, 3) = a(1, 3) - v * dzb(k) * wb(k)
            a(2, 1) = a(2, 1) + v * gx
            a(2, 2) = a(2, 2) - v * dxb(k) * gx
            a(2, 3) = a(2, 3) - v * dzb(k) * gx
            a(3, 1) = a(3, 1) + v * gz
            a(3, 2) = a(3, 2) - v * dxb(k) * gz
            a(3, 3) = a(3, 3) - v * dzb(k) * gz
            f = merge(p(j), rho(j), by_pressure)
            bf = bf + v * f * [wb(k), gx, gz]
            bu = bu + v * u(j) * [wb(k), gx, gz]
            bw = bw + v * w(j) * [wb(k), gx, gz]
        end do
        det = a(1, 1) * (a(2, 2) * a(3, 3) - a(2, 3) * a(3, 2)) &
              - a(1, 2) * (a(2, 1) * a(3, 3) - a(2, 3) * a(3, 1)) &
              + a(1, 3) * (a(2, 1) * a(3, 2) - a(2, 2) * a(3, 1))
        if (abs(det) >= DET_MIN) then
            call solve3(a, det, bf, f, fx, fz)
            ! from the ghost back to the wall particle: x_b - x_g = -gv
            f = f - (gv(1) * fx + gv(2) * fz)
            call solve3(a, det, bu, ug, fx, fz)
            call solve3(a, det, bw, wg, fx, fz)
        else
            ! the Shepard mean, weighted by the kernel's completeness there
            ! (a ghost beyond the free surface sees a few particles of the
            ! surface row, whose mean is not the air's state)
            f = bf(1) / a(1, 1)
            ug = bu(1) / a(1, 1)
            wg = bw(1) / a(1, 1)
            if (a(1, 1) < 1) f = merge(0.0_wp, e%rho0, by_pressure) &
                + a(1, 1) * (f - merge(0.0_wp, e%rho0, by_pressure))
        end if
        if (by_pressure) then
            pb = max(f, 0.0_wp)
            f = e%rho0 * (1 + pb / e%b)**(1 / e%gamma)
        end if
        state = [max(f, e%rho0), ug, wg]
    end subroutine ghost_state

    !> The first unknown of a x = b and the other two (Cramer's rule).
    pure subroutine solve3(a, det, b, f, fx, fz)
        real(wp), intent(in) :: a(3, 3), det, b(3)
        real(wp), intent(out) :: f, fx, fz
        f = (b(1) * (a(2, 2) * a(3, 3) - a(2, 3) * a(3, 2)) &
             - a(1, 2) * (b(2) * a(3, 3) - a(2, 3) * b(3)) &
             + a(1, 3) * (b(2) * a(3, 2) - a(2, 2) * b(3))) / det
        fx = (a(1, 1) * (b(2) * a(3, 3) - a(2, 3) * b(3)) &
              - b(1) * (a(2, 1) * a(3, 3) - a(2, 3) * a(3, 1)) &
              + a(1, 3) * (a(2, 1) * b(3) - b(2) * a(3, 1))) / det
        fz = (a(1, 1) * (a(2, 2) * b(3) - b(2) * a(3, 2)) &
              - a(1, 2) * (a(2, 1) * b(3) - b(2) * a(3, 1)) &
              + b(1) * (a(2, 1) * a(3, 2) - a(2, 2) * a(3, 1))) / det
    end subroutine solve3

    !> The wall particle's velocity (uw, ww in: its own, out: what the
    !> fluid sees) from the ghost's (ug, wg).
    pure subroutine mirror_velocity(mode, gv, uw, ww, ug, wg)
        integer(ip), intent(in) :: mode
        real(wp), intent(in) :: gv(2), ug, wg
        real(wp), intent(inout) :: uw, ww
        real(wp) :: nx, nz, du, dw, dn
        du = ug - uw
        dw = wg - ww
        if (mode == MDBC_FREESLIP) then
            nx = gv(1) / hypot(gv(1), gv(2))
            nz = gv(2) / hypot(gv(1), gv(2))
            dn = du * nx + dw * nz
            uw = uw + du - 2 * dn * nx
            ww = ww + dw - 2 * dn * nz
        else
            uw = uw - du
            ww = ww - dw
        end if
    end subroutine mirror_velocity
end module mdbc
