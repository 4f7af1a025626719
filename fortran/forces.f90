!> The pair sweep: rates of change of every particle from its neighbours.
!>
!> For each pair within 2h (visited once, both sides accumulated) this adds
!> the continuity term, the pressure gradient (with Monaghan's tensile
!> correction where the kernel asks for it), the viscous term, the thermal
!> energy rate and the XSPH velocity correction, as SPHysics2D `ac` does
!> for the options built here.  Boundary-boundary pairs are skipped, as in
!> the original (its cell lists never pair two boundary particles).
!>
!> Shape of the sweep: the particles are gathered into cell order; for each
!> particle the candidates of its half stencil (two contiguous ranges, see
!> `neighbours`) are compacted into a batch of true neighbours, the kernel
!> is evaluated on the batch in one call, and the physics loop runs over
!> the batch with SIMD reductions.  Only about a third of the candidates
!> are neighbours, so the physics is never computed for the rest.
module forces
    use kinds, only: wp, ip
    use status, only: SPH_OK
    use kernels, only: kernel_t, kernel_eval
    use particles, only: particles_t
    use neighbours, only: cell_grid_t, grid_build, grid_ranges, MAX_RANGES
    implicit none
    private
    public :: force_params_t, rates_t, sweep_work_t, rates_alloc, &
              compute_rates, VISC_ARTIFICIAL

    integer(ip), parameter :: VISC_ARTIFICIAL = 1  !< Monaghan (1992)

    !> What the sweep computes, fixed at initialisation.
    type :: force_params_t
        type(kernel_t) :: kernel
        integer(ip) :: viscosity = VISC_ARTIFICIAL
        real(wp) :: alpha = 0        !< artificial viscosity coefficient
        real(wp) :: eta2 = 0         !< (0.1 h)^2, keeps 1/r^2 finite
    end type force_params_t

    !> Rates in the original particle order.
    type :: rates_t
        real(wp), allocatable :: ax(:), az(:)   !< interaction acceleration
        real(wp), allocatable :: ar(:)          !< d rho / dt
        real(wp), allocatable :: ux(:), wx(:)   !< XSPH sums (times -1)
        real(wp), allocatable :: ate(:)         !< thermal energy rate
        real(wp) :: visc_dt = 0   !< max of v_ij.r_ij / (r^2 + eta^2)
    end type rates_t

    !> Cell-sorted copies of the fields a sweep reads, and its batches.
    type :: sweep_work_t
        type(cell_grid_t) :: grid
        real(wp), allocatable :: x(:), z(:), u(:), w(:), rho(:), pr(:), &
                                 p(:), m(:), cs(:)
        real(wp), allocatable :: fl(:)   !< 1 for fluid, 0 for boundary
        real(wp), allocatable :: ax(:), az(:), ar(:), ux(:), wx(:), ate(:)
        integer(ip) :: batch_size = 0
        real(wp), allocatable :: dxb(:), dzb(:), rr2b(:), wb(:), fb(:), tb(:)
        integer(ip), allocatable :: jb(:)
    end type sweep_work_t

contains

    pure subroutine rates_alloc(r, np)
        type(rates_t), intent(inout) :: r
        integer(ip), intent(in) :: np
        allocate (r%ax(np), r%az(np), r%ar(np), r%ux(np), r%wx(np), &
                  r%ate(np), source=0.0_wp)
        r%visc_dt = 0
    end subroutine rates_alloc

    !> Zeroed rates of all particles, then the sum over all pairs.
    subroutine compute_rates(pt, fp, work, r, stat, errmsg)
        type(particles_t), intent(in) :: pt
        type(force_params_t), intent(in) :: fp
        type(sweep_work_t), intent(inout) :: work
        type(rates_t), intent(inout) :: r
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: s, i, n
        call grid_build(work%grid, pt%x, pt%z, pt%iflag, 2 * fp%kernel%h, &
                        stat, errmsg)
        if (stat /= SPH_OK) return
        n = work%grid%n
        call ensure_work(work, pt%np)
        do s = 1, n
            i = work%grid%order(s)
            work%x(s) = pt%x(i)
            work%z(s) = pt%z(i)
            work%u(s) = pt%u(i)
            work%w(s) = pt%w(i)
            work%rho(s) = pt%rho(i)
            work%p(s) = pt%p(i)
            work%pr(s) = pt%p(i) / (pt%rho(i) * pt%rho(i))
            work%m(s) = pt%mass(i)
            work%cs(s) = pt%cs(i)
            work%fl(s) = merge(1.0_wp, 0.0_wp, i > pt%nb)
        end do
        work%ax(1:n) = 0; work%az(1:n) = 0; work%ar(1:n) = 0
        work%ux(1:n) = 0; work%wx(1:n) = 0; work%ate(1:n) = 0
        ! the largest batch: all candidates, nsub + 1 + nsub (2 nsub + 1)
        ! cells
        if (work%batch_size < (2 * work%grid%nsub**2 + 2 * work%grid%nsub &
                               + 1) * work%grid%max_occupancy + 1) then
            work%batch_size = (2 * work%grid%nsub**2 + 2 * work%grid%nsub &
                               + 1) * work%grid%max_occupancy + 8
            if (allocated(work%dxb)) deallocate (work%dxb, work%dzb, &
                                                  work%rr2b, work%wb, work%fb, &
                                                  work%tb, work%jb)
            allocate (work%jb(work%batch_size), work%dxb(work%batch_size), &
                      work%dzb(work%batch_size), work%rr2b(work%batch_size), &
                      work%wb(work%batch_size), work%fb(work%batch_size), &
                      work%tb(work%batch_size))
        end if
        do s = 1, n
            call sweep_particle(work, fp, s, r%visc_dt)
        end do
        r%ax = 0; r%az = 0; r%ar = 0; r%ux = 0; r%wx = 0; r%ate = 0
        do s = 1, n
            i = work%grid%order(s)
            r%ax(i) = work%ax(s)
            r%az(i) = work%az(s)
            r%ar(i) = work%ar(s)
            r%ux(i) = work%ux(s)
            r%wx(i) = work%wx(s)
            r%ate(i) = work%ate(s)
        end do
    end subroutine compute_rates

    subroutine ensure_work(work, np)
        type(sweep_work_t), intent(inout) :: work
        integer(ip), intent(in) :: np
        if (allocated(work%x)) then
            if (size(work%x) >= np) return
            deallocate (work%x, work%z, work%u, work%w, work%rho, work%pr, &
                        work%p, work%m, work%cs, work%fl, work%ax, &
                        work%az, work%ar, work%ux, work%wx, work%ate)
        end if
        allocate (work%x(np), work%z(np), work%u(np), work%w(np), &
                  work%rho(np), work%pr(np), work%p(np), work%m(np), &
                  work%cs(np), work%fl(np), work%ax(np), work%az(np), &
                  work%ar(np), work%ux(np), work%wx(np), work%ate(np))
    end subroutine ensure_work

    !> All pair terms between sorted particle s and its forward candidates.
    subroutine sweep_particle(work, fp, s, visc_dt)
        type(sweep_work_t), intent(inout) :: work
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s
        real(wp), intent(inout) :: visc_dt
        integer(ip) :: lo(MAX_RANGES), hi(MAX_RANGES), t, nr, nbat
        real(wp) :: acc(6)
        nr = work%grid%nsub + 1
        call grid_ranges(work%grid, s, lo(1:nr), hi(1:nr))
        nbat = 0
        do t = 1, nr
            if (hi(t) >= lo(t)) call gather_neighbours(fp%kernel%four_h2, s, &
                lo(t), hi(t), work%x, work%z, work%fl, work%jb, work%dxb, &
                work%dzb, work%rr2b, nbat)
        end do
        if (nbat == 0) return
        ! plain array arguments: through derived-type components the
        ! compiler reloads array descriptors in the loop and cannot
        ! vectorise it
        call pair_terms(fp, s, nbat, work%u, work%w, work%rho, work%pr, &
                        work%p, work%m, work%cs, work%ax, work%az, work%ar, &
                        work%ux, work%wx, work%ate, work%jb, work%dxb, &
                        work%dzb, work%rr2b, work%wb, work%fb, work%tb, acc, &
                        visc_dt)
        work%ax(s) = work%ax(s) + acc(1)
        work%az(s) = work%az(s) + acc(2)
        work%ar(s) = work%ar(s) + acc(3)
        work%ux(s) = work%ux(s) + acc(4)
        work%wx(s) = work%wx(s) + acc(5)
        work%ate(s) = work%ate(s) + acc(6)
    end subroutine sweep_particle

    !> Append the neighbours of sorted particle s among candidates lo..hi
    !> to the batch: within 2h, not coincident, not boundary-boundary.
    pure subroutine gather_neighbours(four_h2, s, lo, hi, x, z, fl, jb, dxb, &
                                      dzb, rr2b, nbat)
        real(wp), intent(in) :: four_h2
        integer(ip), intent(in) :: s, lo, hi
        real(wp), intent(in) :: x(*), z(*), fl(*)
        integer(ip), intent(inout) :: jb(*)
        real(wp), intent(inout) :: dxb(*), dzb(*), rr2b(*)
        integer(ip), intent(inout) :: nbat
        integer(ip) :: j
        real(wp) :: xi, zi, fi, drx, drz, rr2
        xi = x(s); zi = z(s); fi = fl(s)
        do j = lo, hi
            drx = xi - x(j)
            drz = zi - z(j)
            rr2 = drx * drx + drz * drz
            ! store always, advance only on a neighbour: no branch
            jb(nbat + 1) = j
            dxb(nbat + 1) = drx
            dzb(nbat + 1) = drz
            rr2b(nbat + 1) = rr2
            ! a product of merges, not .and.: no unpredictable branches
            nbat = nbat + merge(1_ip, 0_ip, rr2 < four_h2) &
                   * merge(1_ip, 0_ip, rr2 > 1.0e-18_wp) &
                   * merge(1_ip, 0_ip, fi + fl(j) > 0)
        end do
    end subroutine gather_neighbours

    !> Pair terms of sorted particle s with the nbat neighbours of the batch.
    subroutine pair_terms(fp, s, nbat, u, w, rho, pr, p, m, cs, ax, az, ar, &
                          ux, wx, ate, jb, dxb, dzb, rr2b, wb, fb, tb, acc, &
                          visc_dt)
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), pr(*), p(*), m(*), cs(*)
        real(wp), intent(inout) :: ax(*), az(*), ar(*), ux(*), wx(*), ate(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: dxb(*), dzb(*), rr2b(*)
        real(wp), intent(inout) :: wb(*), fb(*), tb(*)
        real(wp), intent(inout) :: acc(6), visc_dt
        integer(ip) :: k, j
        real(wp) :: ui, wi, rhoi, pri, mi, csi, ra, rb, fab
        real(wp) :: axi, azi, ari, uxi, wxi, atei, vdt
        real(wp) :: dux, duz, frx, frz, dot, rhobar_inv, visc, coef, dfu, &
                    mjw, miw, inv_r2, eta2, ah, inv_wdp
        call kernel_eval(fp%kernel, nbat, rr2b, wb, fb)
        if (fp%kernel%tensile) then
            ! Monaghan (2000) tensile correction with SPHysics' factors:
            ! (R_i + R_j) (W / W(dp))^4 added to the pressure term
            ra = merge(0.01_wp * pr(s), 0.2_wp * abs(pr(s)), p(s) > 0)
            inv_wdp = fp%kernel%one_over_wdp
            !$omp simd private(j, fab, rb)
            do k = 1, nbat
                j = jb(k)
                fab = wb(k) * inv_wdp
                fab = fab * fab
                fab = fab * fab
                rb = merge(0.01_wp * pr(j), 0.2_wp * abs(pr(j)), p(j) > 0)
                tb(k) = (ra + rb) * fab
            end do
        else
            tb(1:nbat) = 0
        end if
        ui = u(s); wi = w(s); rhoi = rho(s)
        pri = pr(s); mi = m(s); csi = cs(s)
        eta2 = fp%eta2
        ah = -fp%alpha * 0.5_wp * fp%kernel%h
        axi = 0; azi = 0; ari = 0; uxi = 0; wxi = 0; atei = 0
        vdt = visc_dt
        !$omp simd private(j, dux, duz, frx, frz, dot, rhobar_inv, &
        !$omp& visc, coef, dfu, mjw, miw, inv_r2) &
        !$omp& reduction(+:axi, azi, ari, uxi, wxi, atei) &
        !$omp& reduction(max:vdt)
        do k = 1, nbat
            j = jb(k)
            dux = ui - u(j)
            duz = wi - w(j)
            frx = fb(k) * dxb(k)
            frz = fb(k) * dzb(k)
            dot = dxb(k) * dux + dzb(k) * duz
            inv_r2 = 1 / (rr2b(k) + eta2)
            vdt = max(vdt, dot * inv_r2)
            rhobar_inv = 2 / (rhoi + rho(j))
            ! Monaghan artificial viscosity, acting on approaching pairs
            ! (a merge of plain operands: a merge of expressions blocks SIMD)
            visc = ah * (csi + cs(j)) * merge(dot, 0.0_wp, dot <= 0) &
                   * inv_r2 * rhobar_inv
            coef = pri + pr(j) + tb(k) + visc
            axi = axi - m(j) * coef * frx
            azi = azi - m(j) * coef * frz
            ax(j) = ax(j) + mi * coef * frx
            az(j) = az(j) + mi * coef * frz
            dfu = frx * dux + frz * duz
            ari = ari + m(j) * dfu
            ar(j) = ar(j) + mi * dfu
            atei = atei + m(j) * 0.5_wp * coef * dfu
            ate(j) = ate(j) + mi * 0.5_wp * coef * dfu
            mjw = m(j) * wb(k) * rhobar_inv
            miw = mi * wb(k) * rhobar_inv
            uxi = uxi - dux * mjw
            wxi = wxi - duz * mjw
            ux(j) = ux(j) + dux * miw
            wx(j) = wx(j) + duz * miw
        end do
        acc = [axi, azi, ari, uxi, wxi, atei]
        visc_dt = vdt
    end subroutine pair_terms
end module forces
