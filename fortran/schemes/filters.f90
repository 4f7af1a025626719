!> Density filters of SPHysics2D, applied every ndt_FilterPerform steps.
!>
!> Both act on fluid particles only and sum over fluid neighbours only,
!> including the particle itself, as the original does.
!> - Shepard (zeroth order): rho_i = sum_j m_j W_ij / sum_j V_j W_ij.
!> - MLS (first order, Colagrossi & Landrini 2003): rho_i =
!>   sum_j m_j W_ij (beta0 + beta1 . (r_i - r_j)), where beta is the first
!>   column of the inverse of the moment matrix
!>   A_i = sum_j V_j W_ij [1, d; d, d d^T], d = r_i - r_j.  A matrix the
!>   original deems singular (tiny entries or pivots) falls back to the
!>   Shepard-like beta0 = 1/A_11, beta1 = 0, with the same thresholds.
module filters
    use kinds, only: wp, ip
    use status, only: SPH_OK
    use kernels, only: kernel_t, kernel_eval
    use particles, only: particles_t
    use neighbours, only: cell_grid_t, grid_build, grid_full_ranges, &
                          MAX_FULL_RANGES
    implicit none
    private
    public :: FILTER_NONE, FILTER_SHEPARD, FILTER_MLS, density_filter, &
              mls_beta

    integer(ip), parameter :: FILTER_NONE = 0
    integer(ip), parameter :: FILTER_SHEPARD = 1
    integer(ip), parameter :: FILTER_MLS = 2

contains

    !> Replace the fluid densities by their filtered values (p, cs not set).
    !>
    !> Each particle sums over the full stencil of its cell, the particles
    !> on threads: its sums are added in one order on any number of them.
    subroutine density_filter(pt, k, kind, grid, stat, errmsg)
        type(particles_t), intent(inout) :: pt
        type(kernel_t), intent(in) :: k
        integer(ip), intent(in) :: kind
        type(cell_grid_t), intent(inout) :: grid
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip), allocatable :: mask(:)
        real(wp), allocatable :: xs(:), zs(:), ms(:), vs(:), a(:, :), &
                                 beta(:, :), rsum(:)
        integer(ip) :: n, s, i, cap
        allocate (mask(pt%np))
        mask = 0
        mask(pt%nb + 1:) = pt%iflag(pt%nb + 1:)
        call grid_build(grid, pt%x, pt%z, mask, 2 * k%h, stat, errmsg)
        if (stat /= SPH_OK) return
        n = grid%n
        cap = (2 * grid%nsub + 1)**2 * grid%max_occupancy
        allocate (xs(n), zs(n), ms(n), vs(n), rsum(n), a(6, n), beta(3, n))
        do s = 1, n
            i = grid%order(s)
            xs(s) = pt%x(i); zs(s) = pt%z(i); ms(s) = pt%mass(i)
            vs(s) = pt%mass(i) / pt%rho(i)
        end do
        ! a(1:6, s): moments 1, dx, dz, dx dx, dx dz, dz dz (A is symmetric)
        call filter_sums(grid, k, cap, n, xs, zs, ms, vs, a=a, rsum=rsum)
        if (kind == FILTER_SHEPARD) then
            do s = 1, n
                pt%rho(grid%order(s)) = rsum(s) / a(1, s)
            end do
            return
        end if
        do s = 1, n
            beta(:, s) = mls_beta(a(:, s))
        end do
        call filter_sums(grid, k, cap, n, xs, zs, ms, vs, beta=beta, rsum=rsum)
        do s = 1, n
            pt%rho(grid%order(s)) = rsum(s)
        end do
    end subroutine density_filter

    !> For each sorted particle s, over itself and its neighbours j within
    !> 2h (d = r_s - r_j): without beta, the moments a(:, s) = sum V_j W
    !> [1, d, d d] and rsum(s) = sum m_j W; with beta, rsum(s) =
    !> sum m_j W (beta_1 + beta_2 dx + beta_3 dz) of particle s's beta.
    subroutine filter_sums(grid, k, cap, n, xs, zs, ms, vs, rsum, a, beta)
        type(cell_grid_t), intent(in) :: grid
        type(kernel_t), intent(in) :: k
        integer(ip), intent(in) :: cap, n
        real(wp), intent(in) :: xs(n), zs(n), ms(n), vs(n)
        real(wp), intent(out) :: rsum(n)
        real(wp), intent(out), optional :: a(6, n)
        real(wp), intent(in), optional :: beta(3, n)
        integer(ip), allocatable :: jb(:)
        real(wp), allocatable :: dxb(:), dzb(:), rr2b(:), wb(:), fb(:)
        integer(ip) :: s, t, j, m, nb, nr, lo(MAX_FULL_RANGES), &
                       hi(MAX_FULL_RANGES)
        real(wp) :: shift(MAX_FULL_RANGES), xi, drx, drz, rr2, wv, sm(6), sr
        !$omp parallel default(shared) private(jb, dxb, dzb, rr2b, wb, fb, &
        !$omp& s, t, j, m, nb, nr, lo, hi, shift, xi, drx, drz, rr2, wv, sm, sr)
        allocate (jb(cap), dxb(cap), dzb(cap), rr2b(cap), wb(cap), fb(cap))
        !$omp do schedule(dynamic, 64)
        do s = 1, n
            call grid_full_ranges(grid, grid%pcell(grid%order(s)), lo, hi, &
                                  shift, nr)
            nb = 0
            do t = 1, nr
                xi = xs(s) - shift(t)
                do j = lo(t), hi(t)
                    drx = xi - xs(j); drz = zs(s) - zs(j)
                    rr2 = drx * drx + drz * drz
                    if (rr2 < k%four_h2 .and. rr2 > 1.0e-18_wp) then
                        nb = nb + 1
                        jb(nb) = j; dxb(nb) = drx; dzb(nb) = drz
                        rr2b(nb) = rr2
                    end if
                end do
            end do
            call kernel_eval(k, nb, rr2b, wb, fb)
            if (present(beta)) then
                sr = beta(1, s) * k%w0 * ms(s)
                do m = 1, nb
                    sr = sr + ms(jb(m)) * wb(m) * (beta(1, s) &
                         + beta(2, s) * dxb(m) + beta(3, s) * dzb(m))
                end do
                rsum(s) = sr
            else
                sm = [k%w0 * vs(s), 0.0_wp, 0.0_wp, 0.0_wp, 0.0_wp, 0.0_wp]
                sr = k%w0 * ms(s)
                do m = 1, nb
                    wv = wb(m) * vs(jb(m))
                    sm = sm + wv * [1.0_wp, dxb(m), dzb(m), dxb(m) * dxb(m), &
                                    dxb(m) * dzb(m), dzb(m) * dzb(m)]
                    sr = sr + ms(jb(m)) * wb(m)
                end do
                a(:, s) = sm
                rsum(s) = sr
            end if
        end do
        !$omp end do
        !$omp end parallel
    end subroutine filter_sums

    !> First column of the inverse of the symmetric 3x3 moment matrix.
    !>
    !> Crout LU without pivoting, with the singularity tests of SPHysics2D
    !> (largest entry below 1e-8, smallest absolute row sum below 1e-16,
    !> or a pivot below 1e-14 of the largest): then (1/A_11, 0, 0).
    pure function mls_beta(m) result(beta)
        real(wp), intent(in) :: m(6)
        real(wp) :: beta(3)
        real(wp) :: a(3, 3), l(3, 3), u(3, 3), y(3)
        integer :: r, c
        a = reshape([m(1), m(2), m(3), m(2), m(4), m(5), m(3), m(5), m(6)], &
                    [3, 3])
        if (maxval(abs(a)) < 1.0e-8_wp .or. &
            minval(sum(abs(a), dim=2)) < 1.0e-16_wp) then
            beta = [1 / m(1), 0.0_wp, 0.0_wp]
            return
        end if
        l = 0; u = 0
        do r = 1, 3
            u(r, r) = 1
        end do
        l(:, 1) = a(:, 1)
        u(1, 2:3) = a(1, 2:3) / l(1, 1)
        do c = 2, 3
            do r = c, 3
                l(r, c) = a(r, c) - dot_product(l(r, 1:c - 1), u(1:c - 1, c))
            end do
            do r = c + 1, 3
                u(c, r) = (a(c, r) - dot_product(l(c, 1:c - 1), &
                                                 u(1:c - 1, r))) / l(c, c)
            end do
        end do
        if (abs(min(l(1, 1), l(2, 2), l(3, 3))) &
            < 1.0e-14_wp * abs(max(l(1, 1), l(2, 2), l(3, 3)))) then
            beta = [1 / m(1), 0.0_wp, 0.0_wp]
            return
        end if
        ! solve A beta = e1: L y = e1, then U beta = y
        y(1) = 1 / l(1, 1)
        y(2) = -l(2, 1) * y(1) / l(2, 2)
        y(3) = -(l(3, 1) * y(1) + l(3, 2) * y(2)) / l(3, 3)
        beta(3) = y(3)
        beta(2) = y(2) - u(2, 3) * beta(3)
        beta(1) = y(1) - u(1, 2) * beta(2) - u(1, 3) * beta(3)
    end function mls_beta
end module filters
