!> The linear solve of the implicit viscous step: A x = b for two
!> right-hand sides at once (u and w), A = D - L - U symmetric positive
!> definite with D the diagonal and L = U^T >= 0 the couplings (the masses
!> plus a graph Laplacian of the pairs' dt kappa).  A is held row-compressed
!> with each row's entries below the diagonal first, then those above, for
!> the two triangular sweeps of the preconditioner.
!>
!> The system's arrays live in `stiff_system_t` and are kept from one step
!> to the next, grown when a step needs more: allocating them at every step
!> cost 5 % of the granular collapse in page faults.
module linear_solve
    use kinds, only: wp, ip
    implicit none
    private
    public :: stiff_system_t, system_reserve, system_reserve_entries, &
              ssor_conjugate_gradients, system_bytes

    type :: stiff_system_t
        integer(ip) :: nu = 0          !< unknowns
        !> row k: entries row(k):mid(k)-1 below the diagonal, then
        !> mid(k):row(k+1)-1 above it
        integer(ip), allocatable :: row(:), mid(:), col(:)
        real(wp), allocatable :: val(:)   !< the couplings, >= 0 (A = -val)
        real(wp), allocatable :: diag(:)  !< D
        real(wp), allocatable :: x(:, :)  !< first guess in, solution out
        real(wp), allocatable :: b(:, :)  !< right-hand side
        !> scratch of the iterations
        real(wp), allocatable :: r(:, :), p(:, :), q(:, :), &
                                 t(:, :), wd(:), dtl(:), kd(:)
    end type stiff_system_t

contains

    !> Room for nu unknowns, at least `capacity` when it must grow (the
    !> entries: `system_reserve_entries`).
    subroutine system_reserve(sys, nu, capacity)
        type(stiff_system_t), intent(inout) :: sys
        integer(ip), intent(in) :: nu, capacity
        integer(ip) :: cap
        sys%nu = nu
        if (allocated(sys%diag)) then
            if (size(sys%diag) >= nu) return
            deallocate (sys%row, sys%mid, sys%diag, sys%x, sys%b, sys%r, &
                        sys%p, sys%q, sys%t, sys%wd, sys%dtl, sys%kd)
        end if
        cap = max(nu, capacity, 1)
        allocate (sys%row(cap + 1), sys%mid(cap), sys%diag(cap), &
                  sys%x(2, cap), sys%b(2, cap), sys%r(2, cap), &
                  sys%p(2, cap), sys%q(2, cap), sys%t(2, cap), sys%wd(cap), &
                  sys%dtl(cap), sys%kd(cap))
    end subroutine system_reserve

    !> Room for nnz matrix entries.
    subroutine system_reserve_entries(sys, nnz)
        type(stiff_system_t), intent(inout) :: sys
        integer(ip), intent(in) :: nnz
        integer(ip) :: cap
        cap = max(nnz, 1)
        if (allocated(sys%col)) then
            if (size(sys%col) >= nnz) return
            ! with room to spare: the count changes from step to step
            cap = max(nnz, 3 * size(sys%col) / 2)
            deallocate (sys%col, sys%val)
        end if
        allocate (sys%col(cap), sys%val(cap))
    end subroutine system_reserve_entries

    !> Bytes the system holds.
    pure real(wp) function system_bytes(sys) result(bytes)
        type(stiff_system_t), intent(in) :: sys
        bytes = 0
        if (allocated(sys%diag)) bytes = 4.0_wp * (size(sys%row) &
            + size(sys%mid)) + 8.0_wp * (size(sys%diag) + size(sys%x) &
            + size(sys%b) + size(sys%r) + size(sys%p) &
            + size(sys%q) + size(sys%t) + size(sys%wd) + size(sys%dtl) &
            + size(sys%kd))
        if (allocated(sys%col)) bytes = bytes + 4.0_wp * size(sys%col) &
            + 8.0_wp * size(sys%val)
    end function system_bytes

    !> Solve A x = b from the first guess in sys%x; converged when
    !> |r|_M^-1 <= tol |b|_M^-1 for both components.  `iters`: the
    !> iterations taken, -1 if not converged within maxit.
    subroutine ssor_conjugate_gradients(sys, omega, tol, maxit, iters)
        type(stiff_system_t), intent(inout) :: sys
        real(wp), intent(in) :: omega, tol
        integer(ip), intent(in) :: maxit
        integer(ip), intent(out) :: iters
        iters = 0
        if (sys%nu == 0) return
        call pcg(sys%nu, sys%row, sys%mid, sys%col, sys%val, sys%diag, &
                 sys%x, sys%b, sys%r, sys%p, sys%q, sys%t, sys%wd, sys%dtl, &
                 sys%kd, omega, tol, maxit, iters)
    end subroutine ssor_conjugate_gradients

    !> Conjugate gradients preconditioned by SSOR, in Eisenstat's form:
    !> with D~ = D / omega, M = (D~ - L) D~^-1 (D~ - U) up to a factor, and
    !> CG runs on A^ = (D~ - L)^-1 A (D~ - U)^-1 with the preconditioner D~.
    !> Splitting A = (D~ - L) + (D~ - U) + K, K = D - 2 D~, gives
    !> A^ p = t + (D~ - L)^-1 (p + K t) with t = (D~ - U)^-1 p: one
    !> backward and one forward sweep per iteration and no product with A,
    !> and x gathers alpha t.  The residual is measured in the M^-1 norm,
    !> r^T M^-1 r = r^T D~ r^.  (wd = D~^-1, dtl = D~; the sums are kept in
    !> scalars: an array accumulator went through memory on every row.)
    subroutine pcg(nu, row, mid, col, val, diag, x, b, r, p, q, t, wd, dtl, &
                   kd, omega, tol, maxit, iters)
        integer(ip), intent(in) :: nu, row(nu + 1), mid(nu), col(*)
        real(wp), intent(in) :: val(*), diag(nu), b(2, nu)
        real(wp), intent(inout) :: x(2, nu)
        real(wp), intent(out) :: r(2, nu), p(2, nu), q(2, nu), t(2, nu), &
                                 wd(nu), dtl(nu), kd(nu)
        real(wp), intent(in) :: omega, tol
        integer(ip), intent(in) :: maxit
        integer(ip), intent(out) :: iters
        integer(ip) :: k, it, aa, kk
        real(wp) :: rz(2), rz_new(2), bnorm(2), alpha(2), beta(2), s1, s2, su, &
                    sw
        do k = 1, nu
            wd(k) = omega / diag(k)
            dtl(k) = diag(k) / omega
            kd(k) = (1 - 2 / omega) * diag(k)
        end do
        q = b
        call forward_sweep(q)
        bnorm = 0
        do k = 1, nu
            bnorm = bnorm + q(:, k)**2 * dtl(k)
        end do
        bnorm = max(bnorm, tiny(1.0_wp))
        call apply(x, q)
        r = b - q
        call forward_sweep(r)
        rz = 0
        do k = 1, nu
            rz = rz + r(:, k)**2 * dtl(k)
        end do
        ! the iterations, each one backward and one forward sweep with the
        ! vector updates folded into them (5 passes over the vectors became
        ! 1): p starts at 0 with beta 0, so that the first p is z = D~ r^
        p = 0
        beta = 0
        iters = -1
        do it = 0, maxit
            if (all(rz <= tol**2 * bnorm)) then
                iters = it
                exit
            end if
            if (it == maxit) exit
            ! p <- D~ r^ + beta p and t = (D~ - U)^-1 p, from the last row
            ! up; a row's entries from its far end: they are filled in
            ! ascending order, so the row just solved (the nearest) comes
            ! last and the others' sum need not wait for it (this halved
            ! the sweep)
            do aa = nu, 1, -1
                p(1, aa) = r(1, aa) * dtl(aa) + beta(1) * p(1, aa)
                p(2, aa) = r(2, aa) * dtl(aa) + beta(2) * p(2, aa)
                su = p(1, aa); sw = p(2, aa)
                do kk = row(aa + 1) - 1, mid(aa), -1
                    su = su + val(kk) * t(1, col(kk))
                    sw = sw + val(kk) * t(2, col(kk))
                end do
                t(1, aa) = wd(aa) * su; t(2, aa) = wd(aa) * sw
            end do
            ! q = (D~ - L)^-1 (p + K t), so that A^ p = q + t, and p.A^ p
            s1 = 0; s2 = 0
            do aa = 1, nu
                su = p(1, aa) + kd(aa) * t(1, aa)
                sw = p(2, aa) + kd(aa) * t(2, aa)
                do kk = row(aa), mid(aa) - 1
                    su = su + val(kk) * q(1, col(kk))
                    sw = sw + val(kk) * q(2, col(kk))
                end do
                q(1, aa) = wd(aa) * su; q(2, aa) = wd(aa) * sw
                s1 = s1 + p(1, aa) * (q(1, aa) + t(1, aa))
                s2 = s2 + p(2, aa) * (q(2, aa) + t(2, aa))
            end do
            alpha(1) = merge(rz(1) / s1, 0.0_wp, s1 > 0)
            alpha(2) = merge(rz(2) / s2, 0.0_wp, s2 > 0)
            s1 = 0; s2 = 0
            do k = 1, nu
                x(1, k) = x(1, k) + alpha(1) * t(1, k)
                x(2, k) = x(2, k) + alpha(2) * t(2, k)
                r(1, k) = r(1, k) - alpha(1) * (q(1, k) + t(1, k))
                r(2, k) = r(2, k) - alpha(2) * (q(2, k) + t(2, k))
                s1 = s1 + r(1, k)**2 * dtl(k)
                s2 = s2 + r(2, k)**2 * dtl(k)
            end do
            rz_new(1) = s1; rz_new(2) = s2
            beta = merge(rz_new / rz, 0.0_wp, rz > 0)
            rz = rz_new
        end do
    contains
        !> y <- (D~ - L)^-1 y, in place (row aa reads the rows before it,
        !> already solved; the sums in scalars: an array result here was a
        !> heap temporary per row)
        subroutine forward_sweep(y)
            real(wp), intent(inout) :: y(:, :)
            integer(ip) :: a_, k_
            real(wp) :: su_, sw_
            do a_ = 1, nu
                su_ = y(1, a_); sw_ = y(2, a_)
                do k_ = row(a_), mid(a_) - 1
                    su_ = su_ + val(k_) * y(1, col(k_))
                    sw_ = sw_ + val(k_) * y(2, col(k_))
                end do
                y(1, a_) = wd(a_) * su_; y(2, a_) = wd(a_) * sw_
            end do
        end subroutine forward_sweep

        !> y = A v
        subroutine apply(vv, y)
            real(wp), intent(in) :: vv(:, :)
            real(wp), intent(out) :: y(:, :)
            integer(ip) :: aa, kk
            real(wp) :: yu, yw
            do aa = 1, nu
                yu = diag(aa) * vv(1, aa)
                yw = diag(aa) * vv(2, aa)
                do kk = row(aa), row(aa + 1) - 1
                    yu = yu - val(kk) * vv(1, col(kk))
                    yw = yw - val(kk) * vv(2, col(kk))
                end do
                y(1, aa) = yu
                y(2, aa) = yw
            end do
        end subroutine apply
    end subroutine pcg
end module linear_solve
