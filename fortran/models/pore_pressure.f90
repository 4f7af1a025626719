!> Pore-water pressure of a saturated sediment bed in a two-phase scene:
!> the backpressure of the sediment's equation of state (model.md eq. 20)
!> kept up to date with the water above it.
!>
!> The paper adds to the sediment EOS the weight of the water column above
!> each particle, taken once at the start.  Held fixed, that is wrong as soon
!> as the water moves: when the reservoir of a dam break drains, the sand
!> under it keeps the pore pressure of the full 0.35 m column, its total
!> pressure stands 1-3 kPa above the water's at the bed surface, and the bed
!> is pushed up and out from under the gate (the coarse Spinewine run heaved
!> the bed 1 cm at the gate by 0.1 s and bulldozed a mound of sand ahead of
!> the surge).  A coarse sand is drained on the time scale of the flow (its
!> permeability is of order 1e-2 m/s), so the pore water stays hydrostatic
!> below the local free surface: P_back = rho_w g (eta(x) - z), eta the top of
!> the fluid column (water and saturated sediment) above the particle.  The
!> sediment's own (Tait) pressure is then the intergranular, effective
!> pressure, which mu(I) sees; the force on a sediment particle carries the
!> buoyancy and the water-surface slope.
!>
!> eta(x): the fluid particles binned in columns of one particle spacing;
!> each column's top is its lowest particle's base plus its volume per
!> width (robust to splashes, exact on the initial lattice); the tops are
!> averaged over the columns within one kernel support with a Wendland
!> weight (empty columns left out, so a wall does not pull the surface
!> down), and interpolated linearly to each sediment particle.
module pore_pressure
    use kinds, only: wp, ip
    implicit none
    private
    public :: column_pore_pressure

contains

    !> P_back of each particle where `sediment` is set (others untouched).
    !> `counts`: the particles that make up the fluid columns (active fluid
    !> of every phase); `vol` their volumes m / rho; `dx` the column width
    !> (the particle spacing); `support` the averaging radius; `rho_w` the
    !> pore water's density.
    subroutine column_pore_pressure(x, z, vol, counts, sediment, dx, support, &
                                    rho_w, g, p_back)
        real(wp), intent(in) :: x(:), z(:), vol(:)
        logical, intent(in) :: counts(:), sediment(:)
        real(wp), intent(in) :: dx, support, rho_w, g
        real(wp), intent(inout) :: p_back(:)
        real(wp), allocatable :: vsum(:), zlo(:), top(:), smooth(:)
        logical, allocatable :: full(:)
        real(wp) :: x0, x1, s, wsum, tsum, q, wt, eta
        integer(ip) :: i, k, kk, nbin, m
        if (.not. any(counts)) return
        ! the columns centred on the initial lattice's
        x0 = minval(x, mask=counts) - 0.5_wp * dx
        x1 = maxval(x, mask=counts) + 0.5_wp * dx
        nbin = int((x1 - x0) / dx) + 1
        allocate (vsum(nbin), zlo(nbin), top(nbin), smooth(nbin), full(nbin))
        vsum = 0
        zlo = huge(1.0_wp)
        do i = 1, size(x)
            if (.not. counts(i)) cycle
            k = bin_of(x(i))
            vsum(k) = vsum(k) + vol(i)
            zlo(k) = min(zlo(k), z(i) - 0.5_wp * sqrt(vol(i)))
        end do
        full = vsum > 0
        where (full)
            top = zlo + vsum / dx
        elsewhere
            top = 0
        end where
        m = int(support / dx)
        do k = 1, nbin
            if (.not. full(k)) then
                smooth(k) = 0
                cycle
            end if
            wsum = 0
            tsum = 0
            do kk = max(1, k - m), min(nbin, k + m)
                if (.not. full(kk)) cycle
                q = abs(kk - k) * dx / support
                if (q >= 1) cycle
                wt = (1 - q)**3 * (1 + 3 * q)
                wsum = wsum + wt
                tsum = tsum + wt * top(kk)
            end do
            smooth(k) = tsum / wsum
        end do
        do i = 1, size(x)
            if (.not. sediment(i)) cycle
            ! between the centres of columns k and k + 1
            s = (x(i) - x0) / dx - 0.5_wp
            k = max(1, min(nbin, int(floor(s)) + 1))
            kk = min(nbin, k + 1)
            q = max(0.0_wp, min(1.0_wp, s - (k - 1)))
            if (.not. full(kk)) q = 0
            if (.not. full(k)) q = 1
            eta = (1 - q) * smooth(k) + q * smooth(kk)
            p_back(i) = rho_w * g * max(eta - z(i), 0.0_wp)
        end do
    contains
        pure integer(ip) function bin_of(xx)
            real(wp), intent(in) :: xx
            bin_of = max(1, min(nbin, int((xx - x0) / dx) + 1))
        end function bin_of
    end subroutine column_pore_pressure
end module pore_pressure
