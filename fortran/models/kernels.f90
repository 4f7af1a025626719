!> Smoothing kernels of SPHysics2D in 2D: W and the gradient factor.
!>
!> For a pair at separation r = |r_ij| (support 2h) a kernel gives W(r) and
!> F(r) = W'(r)/r, so that grad_i W_ij = F(r) * (r_i - r_j).  The constants
!> are those of SPHysics2D v2.2, including its rounded Wendland factors
!> (0.557 and 2.7852 in place of 7/(4 pi) and 5 * 7/(4 pi)): a faithful port
!> must normalise as the original does.
!>
!> Kernels used with the tensile correction of Monaghan (2000) in
!> SPHysics2D (Gaussian, cubic spline) report it through `tensile`, with
!> W(dp) at the particle spacing ratio the original uses.
module kernels
    use kinds, only: wp, ip
    implicit none
    private
    public :: kernel_t, kernel_init, kernel_eval, kernel_w, kernel_f, &
              KERNEL_GAUSSIAN, KERNEL_QUADRATIC, KERNEL_CUBIC, &
              KERNEL_WENDLAND, kernel_valid

    integer(ip), parameter :: KERNEL_GAUSSIAN = 1   !< Gaussian, cut at 2h
    integer(ip), parameter :: KERNEL_QUADRATIC = 2  !< Johnson et al. quadratic
    integer(ip), parameter :: KERNEL_CUBIC = 3      !< Monaghan cubic spline
    integer(ip), parameter :: KERNEL_WENDLAND = 5   !< Wendland quintic

    real(wp), parameter :: pi = 3.141592653589793238_wp

    !> Kernel choice and its constants for one smoothing length.
    type :: kernel_t
        integer(ip) :: id = KERNEL_WENDLAND
        real(wp) :: h = 0, h2 = 0, four_h2 = 0, inv_h = 0
        real(wp) :: cw = 0       !< normalisation of W (1/h^2 scaling)
        real(wp) :: cf = 0       !< normalisation of F (1/h^3 scaling)
        real(wp) :: cw_outer = 0 !< cubic spline: W factor for 1 < q < 2
        real(wp) :: cf1 = 0, cf2 = 0, cf_outer = 0  !< cubic spline F
        real(wp) :: w0 = 0       !< W(0), the self contribution
        logical :: tensile = .false.   !< tensile correction applies
        real(wp) :: one_over_wdp = 0   !< 1 / W(dp) for the correction
    end type kernel_t

contains

    !> True for the kernel codes SPHysics2D offers.
    elemental logical function kernel_valid(id)
        integer(ip), intent(in) :: id
        kernel_valid = any(id == [KERNEL_GAUSSIAN, KERNEL_QUADRATIC, &
                                  KERNEL_CUBIC, KERNEL_WENDLAND])
    end function kernel_valid

    !> Set the constants of kernel `id` for smoothing length `h`.
    pure function kernel_init(id, h) result(k)
        integer(ip), intent(in) :: id
        real(wp), intent(in) :: h
        type(kernel_t) :: k
        real(wp) :: a2, aa, wdp, dp
        k%id = id
        k%h = h
        k%h2 = h * h
        k%four_h2 = 4 * k%h2
        k%inv_h = 1 / h
        select case (id)
        case (KERNEL_GAUSSIAN)
            k%cw = 1 / (pi * k%h2)
            k%cf = -2 / (pi * k%h2 * h)
            k%w0 = k%cw
            k%tensile = .true.
            wdp = k%cw * exp(-0.5_wp)       ! (dp/h)^2 = 0.5
        case (KERNEL_QUADRATIC)
            a2 = 10 / (7 * pi * k%h2)
            aa = a2 / h
            k%cw = 21 * a2 / 20
            k%cf = 21 * aa / 20
            k%w0 = k%cw
            k%tensile = .false.
            wdp = 1
        case (KERNEL_CUBIC)
            a2 = 10 / (7 * pi * k%h2)
            aa = a2 / h
            k%cw = a2
            k%cw_outer = 0.25_wp * a2
            k%cf1 = -3 * aa
            k%cf2 = 9 * aa / 4
            k%cf_outer = -3 * aa / 4
            k%w0 = a2
            k%tensile = .true.
            dp = 1 / 1.5_wp
            wdp = a2 * (1 - 1.5_wp * dp**2 + 0.75_wp * dp**3)
        case default   ! KERNEL_WENDLAND
            k%cw = 0.557_wp / k%h2
            k%cf = -2.7852_wp / (k%h2 * h)
            k%w0 = k%cw
            k%tensile = .false.
            wdp = 1
        end select
        k%one_over_wdp = 1 / wdp
    end function kernel_init

    !> W and F = W'(r)/r for n squared separations (0 < rr2 < 4 h^2).
    !>
    !> One call per neighbour batch keeps the kernel choice out of the
    !> pair loop while the loop over the batch vectorises.  Where q/r = 1/h
    !> cancels (Wendland, Gaussian, inner cubic spline) no division is
    !> left: the same value to round-off, at a third of the cost.
    pure subroutine kernel_eval(k, n, rr2, w, f)
        type(kernel_t), intent(in) :: k
        integer(ip), intent(in) :: n
        real(wp), intent(in) :: rr2(n)
        real(wp), intent(out) :: w(n), f(n)
        integer(ip) :: m
        real(wp) :: rad, q, t, t3, inner_w, inner_f, outer_w, outer_f
        select case (k%id)
        case (KERNEL_WENDLAND)
            !$omp simd private(q, t, t3)
            do m = 1, n
                q = sqrt(rr2(m)) * k%inv_h
                t = 1 - 0.5_wp * q
                t3 = t * t * t
                w(m) = k%cw * (2 * q + 1) * (t3 * t)
                f(m) = k%cf * k%inv_h * t3
            end do
        case (KERNEL_CUBIC)
            !$omp simd private(rad, q, t, inner_w, inner_f, outer_w, outer_f)
            do m = 1, n
                rad = sqrt(rr2(m))
                q = rad * k%inv_h
                t = 2 - q
                inner_w = k%cw * (1 - 1.5_wp * q * q + 0.75_wp * q * q * q)
                inner_f = (k%cf1 + k%cf2 * q) * k%inv_h
                outer_w = k%cw_outer * t * t * t
                outer_f = k%cf_outer * t * t / rad
                ! the original switches branch at r^2 > h^2
                w(m) = merge(outer_w, inner_w, rr2(m) > k%h2)
                f(m) = merge(outer_f, inner_f, rr2(m) > k%h2)
            end do
        case (KERNEL_QUADRATIC)
            !$omp simd private(rad, q)
            do m = 1, n
                rad = sqrt(rr2(m))
                q = rad * k%inv_h
                w(m) = k%cw * (0.25_wp * q * q - q + 1)
                f(m) = k%cf * (0.5_wp * q - 1) / rad
            end do
        case default   ! KERNEL_GAUSSIAN
            !$omp simd private(t)
            do m = 1, n
                t = exp(-rr2(m) * k%inv_h * k%inv_h)
                w(m) = k%cw * t
                f(m) = k%cf * k%inv_h * t
            end do
        end select
    end subroutine kernel_eval

    !> W at separation r (r >= 0, zero beyond 2h); for tests and tools.
    elemental real(wp) function kernel_w(k, r) result(w)
        type(kernel_t), intent(in) :: k
        real(wp), intent(in) :: r
        real(wp) :: ww(1), ff(1)
        if (r >= 2 * k%h) then
            w = 0
        else if (r <= 0) then
            w = k%w0
        else
            call kernel_eval(k, 1_ip, [r * r], ww, ff)
            w = ww(1)
        end if
    end function kernel_w

    !> F = W'(r)/r at separation r (0 < r); zero beyond 2h.
    elemental real(wp) function kernel_f(k, r) result(f)
        type(kernel_t), intent(in) :: k
        real(wp), intent(in) :: r
        real(wp) :: ww(1), ff(1)
        if (r >= 2 * k%h .or. r <= 0) then
            f = 0
        else
            call kernel_eval(k, 1_ip, [r * r], ww, ff)
            f = ff(1)
        end if
    end function kernel_f
end module kernels
