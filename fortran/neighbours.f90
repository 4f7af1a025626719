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
!> cells (half of them instead of two thirds).
module neighbours
    use kinds, only: wp, ip
    use status, only: SPH_OK, SPH_LIMIT, set_error
    implicit none
    private
    public :: cell_grid_t, grid_build, grid_ranges, MAX_CELLS, MAX_RANGES

    !> Refuse grids larger than this: it means particles have flown apart.
    integer(ip), parameter :: MAX_CELLS = 50000000
    !> Most ranges grid_ranges returns (nsub + 1, nsub <= 3).
    integer(ip), parameter :: MAX_RANGES = 4

    type :: cell_grid_t
        integer(ip) :: ncx = 0, ncz = 0, ncell = 0
        !> cells per support radius 2h: candidates cover (2 nsub + 1)^2 / 2
        !> cells of side 2h/nsub, fewer non-neighbours for larger nsub
        integer(ip) :: nsub = 2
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
        side = support / g%nsub
        g%inv_side = 1 / side
        ! a margin keeps particles off the upper edges of the grid
        g%xmin = xmin - 0.05_wp * side
        g%zmin = zmin - 0.05_wp * side
        span_x = (xmax - g%xmin) * g%inv_side
        span_z = (zmax - g%zmin) * g%inv_side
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
                ix = int((x(i) - g%xmin) * g%inv_side, ip)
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

    !> The ranges of sorted positions that sorted particle s meets.
    !>
    !> With cells of side 2h/nsub: range 1 holds the particles after s in
    !> its cell and those of the nsub cells east of it; ranges 2..nsub+1
    !> the 2 nsub + 1 cells centred above it in each of the next nsub rows.
    !> An empty range has hi < lo.
    pure subroutine grid_ranges(g, s, lo, hi)
        type(cell_grid_t), intent(in) :: g
        integer(ip), intent(in) :: s
        integer(ip), intent(out) :: lo(:), hi(:)
        integer(ip) :: c, ix, iz, r, cw, ce, rowc
        c = g%cell_of(s)
        ix = mod(c - 1, g%ncx)
        iz = (c - 1) / g%ncx
        lo(1) = s + 1
        hi(1) = g%cell_end(c + min(g%nsub, g%ncx - 1 - ix))
        do r = 1, g%nsub
            if (iz + r < g%ncz) then
                rowc = c + r * g%ncx
                cw = rowc - min(g%nsub, ix)
                ce = rowc + min(g%nsub, g%ncx - 1 - ix)
                lo(r + 1) = g%cell_end(cw - 1) + 1
                hi(r + 1) = g%cell_end(ce)
            else
                lo(r + 1) = 1
                hi(r + 1) = 0
            end if
        end do
    end subroutine grid_ranges
end module neighbours
