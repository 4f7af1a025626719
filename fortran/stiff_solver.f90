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
module stiff_solver
    use kinds, only: wp, ip
    implicit none
    private
    public :: stiff_system_t, system_reserve, system_reserve_entries, &
              system_reserve_blocks, ssor_conjugate_gradients, system_bytes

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
        !> the unknowns' blocks, first(k):first(k+1)-1 for k = 1..nblock:
        !> blocks 1..ncolour are the first colour, the rest the second; no
        !> two blocks of one colour are coupled (set by the caller; one
        !> block unless it says otherwise)
        integer(ip) :: nblock = 1, ncolour = 1
        integer(ip), allocatable :: first(:)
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
        if (allocated(sys%first)) bytes = bytes + 4.0_wp * size(sys%first)
    end function system_bytes

    !> Room for the unknowns' blocks (`ssor_conjugate_gradients`): nb of
    !> them; the caller sets first(1:nb+1), nblock and ncolour.
    subroutine system_reserve_blocks(sys, nb)
        type(stiff_system_t), intent(inout) :: sys
        integer(ip), intent(in) :: nb
        if (allocated(sys%first)) then
            if (size(sys%first) >= nb + 1) return
            deallocate (sys%first)
        end if
        allocate (sys%first(nb + 1))
    end subroutine system_reserve_blocks

    !> Solve A x = b from the first guess in sys%x; converged when
    !> |r|_M^-1 <= tol |b|_M^-1 for both components.  `iters`: the
    !> iterations taken, -1 if not converged within maxit.
    !>
    !> The unknowns come in blocks of two colours (`stiff_system_t`): the
    !> first colour's blocks, then the second's, and no two blocks of one
    !> colour coupled.  The SSOR sweeps in this order keep every coupling,
    !> and the blocks of one colour are swept on threads at once.  Every
    !> sum over the unknowns is made block by block and then added in
    !> block order, so the result is the same to the last bit for any
    !> number of threads.
    subroutine ssor_conjugate_gradients(sys, omega, tol, maxit, iters)
        type(stiff_system_t), intent(inout) :: sys
        real(wp), intent(in) :: omega, tol
        integer(ip), intent(in) :: maxit
        integer(ip), intent(out) :: iters
        iters = 0
        if (sys%nu == 0) return
        if (.not. allocated(sys%first)) then
            ! one block
            call system_reserve_blocks(sys, 1_ip)
            sys%nblock = 1; sys%ncolour = 1
        end if
        if (sys%nblock == 1) then
            sys%first(1) = 1; sys%first(2) = sys%nu + 1
        end if
        call pcg(sys%nu, sys%nblock, sys%ncolour, sys%first, sys%row, &
                 sys%mid, sys%col, sys%val, sys%diag, sys%x, sys%b, sys%r, &
                 sys%p, sys%q, sys%t, sys%wd, sys%dtl, sys%kd, omega, tol, &
                 maxit, iters)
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
    !>
    !> Blocks 1..nc are the first colour, nc+1..nb the second.  A forward
    !> sweep does the first colour's blocks (each reads only itself), then
    !> the second's (each reads itself and the first colour); a backward
    !> sweep the other way round.  The sums over the unknowns go through
    !> per-block parts added in block order, so that every thread computes
    !> the same alpha and beta and leaves the loop at the same iteration.
    subroutine pcg(nu, nb, nc, first, row, mid, col, val, diag, x, b, r, p, &
                   q, t, wd, dtl, kd, omega, tol, maxit, iters)
        integer(ip), intent(in) :: nu, nb, nc, first(nb + 1), row(nu + 1), &
                                   mid(nu), col(*)
        real(wp), intent(in) :: val(*), diag(nu), b(2, nu)
        real(wp), intent(inout) :: x(2, nu)
        real(wp), intent(out) :: r(2, nu), p(2, nu), q(2, nu), t(2, nu), &
                                 wd(nu), dtl(nu), kd(nu)
        real(wp), intent(in) :: omega, tol
        integer(ip), intent(in) :: maxit
        integer(ip), intent(out) :: iters
        integer(ip) :: k, it, aa, kk, blk, colour, lo_blk, hi_blk
        real(wp) :: rz(2), rz_new(2), bnorm(2), alpha(2), beta(2), s1, s2, &
                    su, sw, part(2, nb), part_r(2, nb)
        logical :: done
        iters = -1
        !$omp parallel default(shared) private(k, it, aa, kk, blk, colour, &
        !$omp& lo_blk, hi_blk, rz, rz_new, bnorm, alpha, beta, s1, s2, su, &
        !$omp& sw, done)
        !$omp do schedule(static)
        do blk = 1, nb
            do k = first(blk), first(blk + 1) - 1
                wd(k) = omega / diag(k)
                dtl(k) = diag(k) / omega
                kd(k) = (1 - 2 / omega) * diag(k)
                q(:, k) = b(:, k)
                ! r = b - A x (whole rows: x is complete)
                su = diag(k) * x(1, k)
                sw = diag(k) * x(2, k)
                do kk = row(k), row(k + 1) - 1
                    su = su - val(kk) * x(1, col(kk))
                    sw = sw - val(kk) * x(2, col(kk))
                end do
                r(1, k) = b(1, k) - su
                r(2, k) = b(2, k) - sw
                ! p starts at 0 with beta 0, so that the first p is z = D~ r^
                p(:, k) = 0
            end do
        end do
        !$omp end do
        do colour = 1, 2
            call colour_range(colour, lo_blk, hi_blk)
            !$omp do schedule(static)
            do blk = lo_blk, hi_blk
                call forward_sweep(q, blk)
                call forward_sweep(r, blk)
                part(:, blk) = 0; part_r(:, blk) = 0
                do k = first(blk), first(blk + 1) - 1
                    part(:, blk) = part(:, blk) + q(:, k)**2 * dtl(k)
                    part_r(:, blk) = part_r(:, blk) + r(:, k)**2 * dtl(k)
                end do
            end do
            !$omp end do
        end do
        bnorm = max(block_sum(part), tiny(1.0_wp))
        rz = block_sum(part_r)
        ! the iterations, each one backward and one forward sweep with the
        ! vector updates folded into them (5 passes over the vectors became
        ! 1)
        beta = 0
        done = .false.
        do it = 0, maxit
            if (all(rz <= tol**2 * bnorm)) then
                !$omp single
                iters = it
                !$omp end single nowait
                done = .true.
            end if
            if (done .or. it == maxit) exit
            ! p <- D~ r^ + beta p and t = (D~ - U)^-1 p, from each block's
            ! last row up; a row's entries from its far end: they are
            ! filled in ascending order, so the row just solved (the
            ! nearest) comes last and the others' sum need not wait for it
            ! (this halved the sweep)
            do colour = 2, 1, -1
                call colour_range(colour, lo_blk, hi_blk)
                !$omp do schedule(static)
                do blk = lo_blk, hi_blk
                    do aa = first(blk + 1) - 1, first(blk), -1
                        p(1, aa) = r(1, aa) * dtl(aa) + beta(1) * p(1, aa)
                        p(2, aa) = r(2, aa) * dtl(aa) + beta(2) * p(2, aa)
                        su = p(1, aa); sw = p(2, aa)
                        do kk = row(aa + 1) - 1, mid(aa), -1
                            su = su + val(kk) * t(1, col(kk))
                            sw = sw + val(kk) * t(2, col(kk))
                        end do
                        t(1, aa) = wd(aa) * su; t(2, aa) = wd(aa) * sw
                    end do
                end do
                !$omp end do
            end do
            ! q = (D~ - L)^-1 (p + K t), so that A^ p = q + t, and p.A^ p
            do colour = 1, 2
                call colour_range(colour, lo_blk, hi_blk)
                !$omp do schedule(static)
                do blk = lo_blk, hi_blk
                    s1 = 0; s2 = 0
                    do aa = first(blk), first(blk + 1) - 1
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
                    part(1, blk) = s1; part(2, blk) = s2
                end do
                !$omp end do
            end do
            s1 = sum_in_order(part(1, :)); s2 = sum_in_order(part(2, :))
            alpha(1) = merge(rz(1) / s1, 0.0_wp, s1 > 0)
            alpha(2) = merge(rz(2) / s2, 0.0_wp, s2 > 0)
            !$omp do schedule(static)
            do blk = 1, nb
                s1 = 0; s2 = 0
                do k = first(blk), first(blk + 1) - 1
                    x(1, k) = x(1, k) + alpha(1) * t(1, k)
                    x(2, k) = x(2, k) + alpha(2) * t(2, k)
                    r(1, k) = r(1, k) - alpha(1) * (q(1, k) + t(1, k))
                    r(2, k) = r(2, k) - alpha(2) * (q(2, k) + t(2, k))
                    s1 = s1 + r(1, k)**2 * dtl(k)
                    s2 = s2 + r(2, k)**2 * dtl(k)
                end do
                part_r(1, blk) = s1; part_r(2, blk) = s2
            end do
            !$omp end do
            rz_new(1) = sum_in_order(part_r(1, :))
            rz_new(2) = sum_in_order(part_r(2, :))
            beta = merge(rz_new / rz, 0.0_wp, rz > 0)
            rz = rz_new
        end do
        !$omp end parallel
    contains
        !> The blocks of colour c: lo..hi.
        pure subroutine colour_range(c, lo, hi)
            integer(ip), intent(in) :: c
            integer(ip), intent(out) :: lo, hi
            if (c == 1) then
                lo = 1; hi = nc
            else
                lo = nc + 1; hi = nb
            end if
        end subroutine colour_range

        !> y <- (D~ - L)^-1 y over block blk_, in place (row a_ reads the
        !> rows before it, already solved: its block's, and those of the
        !> first colour; the sums in scalars: an array result here was a
        !> heap temporary per row)
        subroutine forward_sweep(y, blk_)
            real(wp), intent(inout) :: y(:, :)
            integer(ip), intent(in) :: blk_
            integer(ip) :: a_, k_
            real(wp) :: su_, sw_
            do a_ = first(blk_), first(blk_ + 1) - 1
                su_ = y(1, a_); sw_ = y(2, a_)
                do k_ = row(a_), mid(a_) - 1
                    su_ = su_ + val(k_) * y(1, col(k_))
                    sw_ = sw_ + val(k_) * y(2, col(k_))
                end do
                y(1, a_) = wd(a_) * su_; y(2, a_) = wd(a_) * sw_
            end do
        end subroutine forward_sweep

        !> The blocks' parts (2, nb) added in block order.
        pure function block_sum(parts) result(s)
            real(wp), intent(in) :: parts(:, :)
            real(wp) :: s(2)
            s(1) = sum_in_order(parts(1, :))
            s(2) = sum_in_order(parts(2, :))
        end function block_sum
    end subroutine pcg

    !> v(1) + v(2) + ... from the left (`sum` may reorder).
    pure real(wp) function sum_in_order(v) result(s)
        real(wp), intent(in) :: v(:)
        integer(ip) :: k
        s = 0
        do k = 1, size(v)
            s = s + v(k)
        end do
    end function sum_in_order
end module stiff_solver
