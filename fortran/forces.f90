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
    use neighbours, only: cell_grid_t, grid_build, grid_ranges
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
        logical, allocatable :: fluid(:)
        real(wp), allocatable :: ax(:), az(:), ar(:), ux(:), wx(:), ate(:)
        integer(ip) :: batch_size = 0
        integer(ip), allocatable :: jb(:)
        real(wp), allocatable :: dxb(:), dzb(:), rr2b(:), wb(:), fb(:), tb(:)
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
            work%fluid(s) = i > pt%nb
        end do
        work%ax(1:n) = 0; work%az(1:n) = 0; work%ar(1:n) = 0
        work%ux(1:n) = 0; work%wx(1:n) = 0; work%ate(1:n) = 0
        ! the largest batch: the candidates of five cells
        if (work%batch_size < 5 * work%grid%max_occupancy) then
            work%batch_size = 5 * work%grid%max_occupancy + 8
            if (allocated(work%jb)) deallocate (work%jb, work%dxb, work%dzb, &
                                                 work%rr2b, work%wb, work%fb, &
                                                 work%tb)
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
                        work%p, work%m, work%cs, work%fluid, work%ax, &
                        work%az, work%ar, work%ux, work%wx, work%ate)
        end if
        allocate (work%x(np), work%z(np), work%u(np), work%w(np), &
                  work%rho(np), work%pr(np), work%p(np), work%m(np), &
                  work%cs(np), work%fluid(np), work%ax(np), work%az(np), &
                  work%ar(np), work%ux(np), work%wx(np), work%ate(np))
    end subroutine ensure_work

    !> Gather the neighbours of sorted particle s within 2h into the batch.
    pure subroutine gather_batch(work, four_h2, s, lo, hi, nbat)
        type(sweep_work_t), intent(inout) :: work
        real(wp), intent(in) :: four_h2
        integer(ip), intent(in) :: s, lo, hi
        integer(ip), intent(inout) :: nbat
        integer(ip) :: j
        real(wp) :: xi, zi, drx, drz, rr2
        logical :: fi, keep
        xi = work%x(s); zi = work%z(s); fi = work%fluid(s)
        do j = lo, hi
            drx = xi - work%x(j)
            drz = zi - work%z(j)
            rr2 = drx * drx + drz * drz
            ! store unconditionally, advance only on a neighbour: no branch
            work%jb(nbat + 1) = j
            work%dxb(nbat + 1) = drx
            work%dzb(nbat + 1) = drz
            work%rr2b(nbat + 1) = rr2
            keep = rr2 < four_h2 .and. rr2 > 1.0e-18_wp .and. &
                   (fi .or. work%fluid(j))
            nbat = nbat + merge(1_ip, 0_ip, keep)
        end do
    end subroutine gather_batch

    !> All pair terms between sorted particle s and its forward neighbours.
    subroutine sweep_particle(work, fp, s, visc_dt)
        type(sweep_work_t), intent(inout) :: work
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s
        real(wp), intent(inout) :: visc_dt
        integer(ip) :: lo1, hi1, lo2, hi2, nbat, m, j
        real(wp) :: ui, wi, rhoi, pri, mi, csi
        real(wp) :: axi, azi, ari, uxi, wxi, atei, vdt
        real(wp) :: dux, duz, frx, frz, dot, rhobar_inv, p_v, visc, coef, &
                    dfu, mjw, miw, fab, ra, rb
        call grid_ranges(work%grid, s, lo1, hi1, lo2, hi2)
        nbat = 0
        call gather_batch(work, fp%kernel%four_h2, s, lo1, hi1, nbat)
        call gather_batch(work, fp%kernel%four_h2, s, lo2, hi2, nbat)
        if (nbat == 0) return
        call kernel_eval(fp%kernel, nbat, work%rr2b, work%wb, work%fb)
        if (fp%kernel%tensile) then
            ! Monaghan (2000) tensile correction with SPHysics' factors:
            ! (R_i + R_j) (W / W(dp))^4 added to the pressure term
            ra = merge(0.01_wp * work%pr(s), 0.2_wp * abs(work%pr(s)), &
                       work%p(s) > 0)
            !$omp simd private(j, fab, rb)
            do m = 1, nbat
                j = work%jb(m)
                fab = work%wb(m) * fp%kernel%one_over_wdp
                fab = fab * fab
                fab = fab * fab
                rb = merge(0.01_wp * work%pr(j), 0.2_wp * abs(work%pr(j)), &
                           work%p(j) > 0)
                work%tb(m) = (ra + rb) * fab
            end do
        else
            work%tb(1:nbat) = 0
        end if
        ui = work%u(s); wi = work%w(s); rhoi = work%rho(s)
        pri = work%pr(s); mi = work%m(s); csi = work%cs(s)
        axi = 0; azi = 0; ari = 0; uxi = 0; wxi = 0; atei = 0; vdt = visc_dt
        !$omp simd private(j, dux, duz, frx, frz, dot, rhobar_inv, p_v, &
        !$omp& visc, coef, dfu, mjw, miw) &
        !$omp& reduction(+:axi, azi, ari, uxi, wxi, atei) reduction(max:vdt)
        do m = 1, nbat
            j = work%jb(m)
            dux = ui - work%u(j)
            duz = wi - work%w(j)
            frx = work%fb(m) * work%dxb(m)
            frz = work%fb(m) * work%dzb(m)
            dot = work%dxb(m) * dux + work%dzb(m) * duz
            vdt = max(vdt, dot / (work%rr2b(m) + fp%eta2))
            rhobar_inv = 2 / (rhoi + work%rho(j))
            p_v = pri + work%pr(j) + work%tb(m)
            ! Monaghan artificial viscosity, acting on approaching pairs
            visc = merge(-fp%alpha * 0.5_wp * (csi + work%cs(j)) &
                         * fp%kernel%h * dot / (work%rr2b(m) + fp%eta2) &
                         * rhobar_inv, 0.0_wp, dot <= 0)
            coef = p_v + visc
            axi = axi - work%m(j) * coef * frx
            azi = azi - work%m(j) * coef * frz
            work%ax(j) = work%ax(j) + mi * coef * frx
            work%az(j) = work%az(j) + mi * coef * frz
            dfu = frx * dux + frz * duz
            ari = ari + work%m(j) * dfu
            work%ar(j) = work%ar(j) + mi * dfu
            atei = atei + work%m(j) * 0.5_wp * coef * dfu
            work%ate(j) = work%ate(j) + mi * 0.5_wp * coef * dfu
            mjw = work%m(j) * work%wb(m) * rhobar_inv
            miw = mi * work%wb(m) * rhobar_inv
            uxi = uxi - dux * mjw
            wxi = wxi - duz * mjw
            work%ux(j) = work%ux(j) + dux * miw
            work%wx(j) = work%wx(j) + duz * miw
        end do
        work%ax(s) = work%ax(s) + axi
        work%az(s) = work%az(s) + azi
        work%ar(s) = work%ar(s) + ari
        work%ux(s) = work%ux(s) + uxi
        work%wx(s) = work%wx(s) + wxi
        work%ate(s) = work%ate(s) + atei
        visc_dt = vdt
    end subroutine sweep_particle
end module forces
