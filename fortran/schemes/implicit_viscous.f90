!> The granular viscous term implicit in the velocity: the linear system
!> of the pairs the last sweep collected (`granular_pairs`,
!> `multiphase_pairs` in `sweep`), solved by `linear_solve`.
module implicit_viscous
    use kinds, only: wp, ip
    use sweep, only: sweep_work_t
    use linear_solve, only: system_reserve, system_reserve_entries, &
                            ssor_conjugate_gradients
    implicit none
    private
    public :: implicit_viscous_step

contains

    !> The granular viscous term over a step dt, implicit in the velocity
    !> where it is stiff: solves m_i u_i + dt sum_j kappa_ij (u_i - u_j) =
    !> m_i u*_i (u*: the velocity after the other forces) by conjugate
    !> gradients (module linear_solve) on the pairs of the last
    !> sweep (`granular_pairs`, `multiphase_pairs`).  The matrix is
    !> symmetric positive definite (the masses plus a graph Laplacian of
    !> kappa >= 0); u and w are solved together.  A capped viscosity
    !> eta_max then costs iterations, not the explicit time step
    !> c_nu h^2 / nu_max.
    !>
    !> Only the stiff particles, sigma_i = dt sum_j kappa_ij / m_i > 0.01,
    !> are unknowns.  The others (the water of a two-phase scene: sigma
    !> about 1e-6) take the term explicitly, which is stable and as
    !> accurate there (forward Euler's damping 1 - sigma against backward
    !> Euler's 1 / (1 + sigma): they differ by sigma^2; a threshold of 1/4
    !> moved the collapse's runout by 2 %): a pair of two of them from u*, a
    !> pair with a stiff particle from that particle's new velocity, which
    !> enters the stiff row as a given velocity as a boundary particle's
    !> does; each pair's momentum exchange stays equal and opposite.  On
    !> the movable bed the system shrinks to the sand at rest (the matrix
    !> is streamed from memory at every iteration, so its size is the
    !> cost), and the water's own pairs never come here
    !> (`multiphase_pairs`: 10 % of that run).
    !>
    !> The iterations start from u* + 2 c1 - c2, corr = (c1, c2) (4, np)
    !> the changes the last two steps made (they vary slowly: the linear
    !> extrapolation took a fifth fewer iterations than c1 alone), and
    !> corr becomes (this step's, c1).  The preconditioner is SSOR with the
    !> factor omega (1.7: on the collapse at dx 0.79 mm 28 iterations
    !> against the diagonal's 108 for the same accuracy, 23 with the
    !> extrapolation; the first 300 steps, tol 1e-9).  Converged when
    !> |r|_M^-1 <= tol |b|_M^-1 for both components; `iters` the
    !> iterations taken (-1: not converged within maxit).
    subroutine implicit_viscous_step(work, u, w, iflag, corr, dt, tol, maxit, &
                                     omega, iters)
        type(sweep_work_t), intent(inout) :: work
        real(wp), intent(inout) :: u(:), w(:)   !< original order, fluid: u*
        integer(ip), intent(in) :: iflag(:)
        real(wp), intent(inout) :: corr(:, :)
        real(wp), intent(in) :: dt, tol
        integer(ip), intent(in) :: maxit
        real(wp), intent(in) :: omega   !< SSOR factor, in (0, 2)
        integer(ip), intent(out) :: iters
        real(wp), parameter :: SIGMA_STIFF = 0.01_wp
        integer(ip) :: n, nu, s, i, k, a, b, ka, kb, lo, up, c
        real(wp) :: kap
        n = work%grid%n
        associate (v0 => work%iv%v0, dv => work%iv%dv, d => work%iv%dsum, &
                   idx => work%iv%idx, node => work%iv%node, &
                   fill => work%iv%fill, fill_up => work%iv%fill_up, &
                   fluid => work%iv%fluid, sys => work%iv%sys, &
                   m => work%m)
            ! v0: u* of the fluid, the given velocity of the others (the
            ! passes over the particles on all threads, one entry each)
            !$omp parallel do schedule(static) private(i)
            do s = 1, n
                i = work%grid%order(s)
                fluid(s) = work%fl(s) > 0.5_wp .and. iflag(i) /= 0
                if (fluid(s)) then
                    v0(1, s) = u(i); v0(2, s) = w(i)
                else
                    v0(1, s) = work%u(s); v0(2, s) = work%w(s)
                end if
                dv(:, s) = 0
            end do
            ! sigma_i m_i = dt d_i, d: each particle's sum of kappa (the
            ! sweep gathered it)
            nu = 0
            do s = 1, n
                idx(s) = 0
                if (fluid(s) .and. dt * d(s) > SIGMA_STIFF * m(s)) then
                    nu = nu + 1
                    idx(s) = nu
                    node(nu) = s
                end if
            end do
            call system_reserve(sys, nu, n)   ! (nu <= n)
            !$omp parallel do schedule(static) private(s, i)
            do k = 1, nu
                s = node(k)
                i = work%grid%order(s)
                sys%b(:, k) = m(s) * v0(:, s)
                sys%x(:, k) = v0(:, s) + 2 * corr(1:2, i) - corr(3:4, i)
                sys%diag(k) = m(s) + dt * d(s)
            end do
            ! the stiff rows: their couplings to each other as a row-
            ! compressed matrix (both directions of each pair: the product
            ! gathers along a row, with no scatter), each row's entries
            ! below the diagonal first, then those above; a given velocity
            ! goes to the right-hand side.  The explicit pairs' changes
            ! gather in dv.
            fill(1:nu) = 0
            fill_up(1:nu) = 0
            do c = 1, work%nchunk
                if (work%ch(c)%npair == 0) cycle
                associate (vpi => work%ch(c)%vpi, vpj => work%ch(c)%vpj, &
                           vpk => work%ch(c)%vpk)
                do k = 1, work%ch(c)%npair
                    a = vpi(k); b = vpj(k)
                    ka = idx(a); kb = idx(b)
                    kap = dt * vpk(k)
                    if (ka > 0 .and. kb > 0) then
                        lo = max(ka, kb); up = min(ka, kb)
                        fill(lo) = fill(lo) + 1
                        fill_up(up) = fill_up(up) + 1
                    else if (ka > 0) then
                        sys%b(:, ka) = sys%b(:, ka) + kap * v0(:, b)
                    else if (kb > 0) then
                        sys%b(:, kb) = sys%b(:, kb) + kap * v0(:, a)
                    else
                        if (fluid(a)) dv(:, a) = dv(:, a) &
                                                 - kap * (v0(:, a) - v0(:, b))
                        if (fluid(b)) dv(:, b) = dv(:, b) &
                                                 + kap * (v0(:, a) - v0(:, b))
                    end if
                end do
                end associate
            end do
            sys%row(1) = 1
            do k = 1, nu
                sys%mid(k) = sys%row(k) + fill(k)
                sys%row(k + 1) = sys%mid(k) + fill_up(k)
            end do
            call system_reserve_entries(sys, sys%row(nu + 1) - 1)
            fill(1:nu) = sys%row(1:nu)
            fill_up(1:nu) = sys%mid(1:nu)
            do c = 1, work%nchunk
                if (work%ch(c)%npair == 0) cycle
                associate (vpi => work%ch(c)%vpi, vpj => work%ch(c)%vpj, &
                           vpk => work%ch(c)%vpk)
                do k = 1, work%ch(c)%npair
                    ka = idx(vpi(k)); kb = idx(vpj(k))
                    if (ka == 0 .or. kb == 0) cycle
                    kap = dt * vpk(k)
                    lo = max(ka, kb); up = min(ka, kb)
                    ! row lo: below its diagonal; row up: above it
                    sys%col(fill(lo)) = up; sys%val(fill(lo)) = kap
                    fill(lo) = fill(lo) + 1
                    sys%col(fill_up(up)) = lo; sys%val(fill_up(up)) = kap
                    fill_up(up) = fill_up(up) + 1
                end do
                end associate
            end do
            call ssor_conjugate_gradients(sys, omega, tol, maxit, iters)
            ! an explicit particle's pairs with stiff ones, from their new
            ! velocity (the momentum the stiff row gave up)
            do c = 1, work%nchunk
                if (work%ch(c)%npair == 0) cycle
                associate (vpi => work%ch(c)%vpi, vpj => work%ch(c)%vpj, &
                           vpk => work%ch(c)%vpk)
                do k = 1, work%ch(c)%npair
                    a = vpi(k); b = vpj(k)
                    ka = idx(a); kb = idx(b)
                    if ((ka > 0) .eqv. (kb > 0)) cycle
                    kap = dt * vpk(k)
                    if (ka > 0 .and. fluid(b)) then
                        dv(:, b) = dv(:, b) + kap * (sys%x(:, ka) - v0(:, b))
                    else if (kb > 0 .and. fluid(a)) then
                        dv(:, a) = dv(:, a) + kap * (sys%x(:, kb) - v0(:, a))
                    end if
                end do
                end associate
            end do
            !$omp parallel do schedule(static) private(i)
            do s = 1, n
                if (.not. fluid(s)) cycle
                i = work%grid%order(s)
                if (idx(s) > 0) then
                    u(i) = sys%x(1, idx(s)); w(i) = sys%x(2, idx(s))
                else
                    u(i) = v0(1, s) + dv(1, s) / m(s)
                    w(i) = v0(2, s) + dv(2, s) / m(s)
                end if
                corr(3:4, i) = corr(1:2, i)
                corr(1, i) = u(i) - v0(1, s); corr(2, i) = w(i) - v0(2, s)
            end do
        end associate
    end subroutine implicit_viscous_step
end module implicit_viscous
