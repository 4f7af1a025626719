!> Cell grid with particles sorted by cell.
!>
!> Cells are numbered row by row (x fastest).  A counting sort, stable in
!> the particle index, gives each cell a contiguous range of sorted
!> positions.  SPHysics sweeps cells of side 2h with a half stencil (same
!> cell, east, north-west, north, north-east); here the cells have side
!> 2h/nsub (nsub = 2 by default) and the half stencil becomes nsub + 1
!> contiguous ranges per particle: the rest of its own row segment, and
!> one segment in each of the nsub rows above.  Each pair is visited once,
!> and with nsub = 2 a third fewer candidates lie beyond 2h than with 2h
!> cells (half of them instead of two thirds).  A grid periodic in x has
!> whole cells across the period; a segment that crosses its end is split
!> in two, the wrapped part carrying the shift of one period.
module neighbours
    use kinds, only: wp, ip
    use status, only: SPH_OK, SPH_LIMIT, SPH_BLOWUP, set_error
    implicit none
    private
    public :: cell_grid_t, grid_build, grid_ranges, grid_full_ranges, &
              MAX_CELLS, MAX_RANGES, MAX_FULL_RANGES

    !> Refuse grids larger than this: it means particles have flown apart.
    integer(ip), parameter :: MAX_CELLS = 50000000
    !> Most ranges grid_ranges returns (periodic: 2 + 2 nsub, nsub <= 3).
    integer(ip), parameter :: MAX_RANGES = 8
    !> Most ranges grid_full_ranges returns (2 nsub + 1 rows, each split in
    !> two where it wraps, nsub <= 3).
    integer(ip), parameter :: MAX_FULL_RANGES = 14

    type :: cell_grid_t
        integer(ip) :: ncx = 0, ncz = 0, ncell = 0
        !> cells per support radius 2h: candidates cover (2 nsub + 1)^2 / 2
        !> cells of side 2h/nsub, fewer non-neighbours for larger nsub
        integer(ip) :: nsub = 2
        !> periodic in x over [x0, x0 + length_x): set by the caller
        logical :: periodic_x = .false.
        real(wp) :: x0 = 0, length_x = 0
        real(wp) :: inv_side_x = 0   !< 1 / cell width in x
        integer(ip) :: n = 0              !< particles in the grid
        integer(ip) :: max_occupancy = 0  !< most particles in one cell
        real(wp) :: xmin = 0, zmin = 0, inv_side = 0
        integer(ip), allocatable :: cell_end(:)  !< (0:ncell), prefix sums
        integer(ip), allocatable :: order(:)     !< sorted pos -> particle
        integer(ip), allocatable :: cell_of(:)   !< sorted pos -> cell
        integer(ip), allocatable :: pcell(:)     !< particle -> cell (work)
    end type cell_grid_t

contains

    !> Sort the active particles (iflag /= 0) into cells of side
    !> `support / g%nsub`.
    subroutine grid_build(g, x, z, iflag, support, stat, errmsg)
        type(cell_grid_t), intent(inout) :: g
        real(wp), intent(in) :: x(:), z(:)
        integer(ip), intent(in) :: iflag(:)
        real(wp), intent(in) :: support
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: i, c, np, ix, iz, s
        real(wp) :: xmin, xmax, zmin, zmax, span_x, span_z, side
        character(len=160) :: buf
        stat = SPH_OK
        np = size(x)
        if (.not. allocated(g%pcell)) then
            allocate (g%pcell(np), g%order(np), g%cell_of(np))
        end if
        xmin = huge(1.0_wp); xmax = -huge(1.0_wp)
        zmin = huge(1.0_wp); zmax = -huge(1.0_wp)
        do i = 1, np
            if (iflag(i) /= 0) then
                xmin = min(xmin, x(i)); xmax = max(xmax, x(i))
                zmin = min(zmin, z(i)); zmax = max(zmax, z(i))
            end if
        end do
        if (.not. (abs(xmin) <= huge(1.0_wp) .and. abs(xmax) <= huge(1.0_wp) &
                   .and. abs(zmin) <= huge(1.0_wp) .and. &
                   abs(zmax) <= huge(1.0_wp)) .or. &
            any(iflag /= 0 .and. .not. (abs(x) <= huge(1.0_wp) .and. &
                                       abs(z) <= huge(1.0_wp)))) then
            ! (min and max may skip a NaN; its cell index would be garbage)
            do i = 1, np
                if (iflag(i) /= 0 .and. .not. (abs(x(i)) <= huge(1.0_wp) &
                    .and. abs(z(i)) <= huge(1.0_wp))) exit
            end do
            write (buf, '(a,i0,a,2es11.3)') 'particle ', min(i, np), &
                ' has a position that is not finite: x, z =', x(min(i, np)), &
                z(min(i, np))
            call set_error(stat, errmsg, SPH_BLOWUP, trim(buf))
            return
        end if
        side = support / g%nsub
        g%inv_side = 1 / side
        ! a margin keeps particles off the upper edges of the grid
        g%xmin = xmin - 0.05_wp * side
        g%zmin = zmin - 0.05_wp * side
        span_x = (xmax - g%xmin) * g%inv_side
        span_z = (zmax - g%zmin) * g%inv_side
        g%inv_side_x = g%inv_side
        if (g%periodic_x) then
            ! whole cells across the period, each at least 2h/nsub wide
            g%xmin = g%x0
            span_x = real(int(g%length_x * g%inv_side, ip), wp) - 1
            if (span_x + 1 < 2 * g%nsub + 1) then
                write (buf, '(a,es11.4,a,es11.4,a)') 'the periodic length ', &
                    g%length_x, ' is shorter than 5 times h (', &
                    support / 2, '): no room for a periodic neighbour search'
                call set_error(stat, errmsg, SPH_LIMIT, trim(buf))
                return
            end if
            g%inv_side_x = (span_x + 1) / g%length_x
        end if
        if (.not. (span_x * span_z < real(MAX_CELLS, wp)) .or. &
            span_x /= span_x .or. span_z /= span_z) then
            write (buf, '(a,es10.3,a,es10.3,a,es10.3,a,es10.3,a)') &
                'particles spread over x in [', xmin, ', ', xmax, &
                '] and z in [', zmin, ', ', zmax, &
                ']: too many cells of side 2h'
            call set_error(stat, errmsg, SPH_LIMIT, trim(buf))
            return
        end if
        g%ncx = int(span_x, ip) + 1
        g%ncz = int(span_z, ip) + 1
        g%ncell = g%ncx * g%ncz
        if (allocated(g%cell_end)) then
            if (ubound(g%cell_end, 1) < g%ncell) deallocate (g%cell_end)
        end if
        if (.not. allocated(g%cell_end)) then
            ! headroom so that a slowly growing grid is not reallocated each step
            allocate (g%cell_end(0:g%ncell + g%ncell / 4 + 16))
        end if
        g%cell_end(0:g%ncell) = 0
        g%n = 0
        do i = 1, np
            if (iflag(i) /= 0) then
                ix = int((x(i) - g%xmin) * g%inv_side_x, ip)
                ! (periodic: x is in [x0, x0 + length) but round-off may
                ! put a particle at the very end into one cell too far)
                ix = min(max(ix, 0_ip), g%ncx - 1)
                iz = int((z(i) - g%zmin) * g%inv_side, ip)
                c = ix + iz * g%ncx + 1
                g%pcell(i) = c
                g%cell_end(c) = g%cell_end(c) + 1
                g%n = g%n + 1
            else
                g%pcell(i) = 0
            end if
        end do
        g%max_occupancy = maxval(g%cell_end(1:g%ncell))
        do c = 1, g%ncell
            g%cell_end(c) = g%cell_end(c) + g%cell_end(c - 1)
        end do
        ! fill backwards so that each cell keeps ascending particle order
        do i = np, 1, -1
            c = g%pcell(i)
            if (c > 0) then
                s = g%cell_end(c)
                g%order(s) = i
                g%cell_of(s) = c
                g%cell_end(c) = s - 1
            end if
        end do
        ! cell_end(c) now holds the start-1 of cell c, i.e. end of c-1
        do c = 1, g%ncell
            g%cell_end(c - 1) = g%cell_end(c)
        end do
        g%cell_end(g%ncell) = g%n
    end subroutine grid_build

    !> The ranges of sorted positions that sorted particle s meets, and
    !> the shift to add to the x of their particles.
    !>
    !> With cells of side 2h/nsub: the particles after s in its cell and
    !> those of the nsub cells east of it, then in each of the next nsub rows
    !> the 2 nsub + 1 cells centred above it.  In a periodic grid a segment
    !> that crosses the end of the period is split in two, the wrapped part
    !> shifted by the period.  Returns the number of ranges n.
    pure subroutine grid_ranges(g, s, lo, hi, shift, n)
        type(cell_grid_t), intent(in) :: g
        integer(ip), intent(in) :: s
        integer(ip), intent(out) :: lo(:), hi(:), n
        real(wp), intent(out) :: shift(:)
        integer(ip) :: c, ix, iz, r, rowc
        c = g%cell_of(s)
        ix = mod(c - 1, g%ncx)
        iz = (c - 1) / g%ncx
        n = 1
        lo(1) = s + 1
        shift(1) = 0
        if (.not. g%periodic_x) then
            hi(1) = g%cell_end(c + min(g%nsub, g%ncx - 1 - ix))
            do r = 1, g%nsub
                if (iz + r >= g%ncz) exit
                rowc = c + r * g%ncx
                n = n + 1
                lo(n) = g%cell_end(rowc - min(g%nsub, ix) - 1) + 1
                hi(n) = g%cell_end(rowc + min(g%nsub, g%ncx - 1 - ix))
                shift(n) = 0
            end do
            return
        end if
        ! periodic in x: cells ix - nsub .. ix + nsub of a row may wrap
        hi(1) = g%cell_end(c + min(g%nsub, g%ncx - 1 - ix))
        if (ix + g%nsub >= g%ncx) then
            n = n + 1
            lo(n) = g%cell_end(c - ix - 1) + 1
            hi(n) = g%cell_end(c - ix + ix + g%nsub - g%ncx)
            shift(n) = g%length_x
        end if
        do r = 1, g%nsub
            if (iz + r >= g%ncz) exit
            rowc = c + r * g%ncx      ! the cell above, same ix
            n = n + 1
            lo(n) = g%cell_end(rowc - min(g%nsub, ix) - 1) + 1
            hi(n) = g%cell_end(rowc + min(g%nsub, g%ncx - 1 - ix))
            shift(n) = 0
            if (ix - g%nsub < 0) then       ! west part wraps to the end
                n = n + 1
                lo(n) = g%cell_end(rowc - ix + g%ncx + ix - g%nsub - 1) + 1
                hi(n) = g%cell_end(rowc - ix + g%ncx - 1)
                shift(n) = -g%length_x
            end if
            if (ix + g%nsub >= g%ncx) then  ! east part wraps to the start
                n = n + 1
                lo(n) = g%cell_end(rowc - ix - 1) + 1
                hi(n) = g%cell_end(rowc - ix + ix + g%nsub - g%ncx)
                shift(n) = g%length_x
            end if
        end do
    end subroutine grid_ranges

    !> The ranges of sorted positions of every cell within nsub cells of
    !> cell c (the full stencil, both directions): all the candidates of a
    !> particle in c, for the few particles whose every neighbour is wanted
    !> (floating bodies).  The particles of range t are to be compared with
    !> x - shift(t), as in `grid_ranges`.  The particle itself is included.
    pure subroutine grid_full_ranges(g, c, lo, hi, shift, n)
        type(cell_grid_t), intent(in) :: g
        integer(ip), intent(in) :: c
        integer(ip), intent(out) :: lo(:), hi(:), n
        real(wp), intent(out) :: shift(:)
        integer(ip) :: ix, iz, r, row0, a, b
        ix = mod(c - 1, g%ncx)
        iz = (c - 1) / g%ncx
        n = 0
        do r = max(iz - g%nsub, 0_ip), min(iz + g%nsub, g%ncz - 1)
            row0 = r * g%ncx          ! cells row0 + 1 .. row0 + ncx
            a = max(ix - g%nsub, 0_ip)
            b = min(ix + g%nsub, g%ncx - 1)
            n = n + 1
            lo(n) = g%cell_end(row0 + a) + 1
            hi(n) = g%cell_end(row0 + b + 1)
            shift(n) = 0
            if (.not. g%periodic_x) cycle
            if (ix - g%nsub < 0) then       ! the west end wraps to the east
                n = n + 1
                lo(n) = g%cell_end(row0 + g%ncx + ix - g%nsub) + 1
                hi(n) = g%cell_end(row0 + g%ncx)
                shift(n) = -g%length_x
            end if
            if (ix + g%nsub >= g%ncx) then  ! the east end wraps to the west
                n = n + 1
                lo(n) = g%cell_end(row0) + 1
                hi(n) = g%cell_end(row0 + ix + g%nsub - g%ncx + 1)
                shift(n) = g%length_x
            end if
        end do
    end subroutine grid_full_ranges
end module neighbours
