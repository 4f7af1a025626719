!> The particle state: a structure of arrays in the original particle order.
!>
!> Order as in SPHysics: 1..nbf fixed boundary particles, nbf+1..nb moving
!> boundary particles (gate, paddle, ...), nb+1..np fluid.  Keeping that
!> order lets object ranges stay contiguous; the force sweep works on a
!> cell-sorted copy (see `sweep`).
module particles
    use kinds, only: wp, ip
    implicit none
    private
    public :: particles_t, particles_alloc, NFIELD, F_X, F_Z, F_U, F_W, &
              F_RHO, F_P, F_MASS, F_TE

    !> Columns of the state array exchanged with Python.
    integer(ip), parameter :: F_X = 1, F_Z = 2, F_U = 3, F_W = 4, &
                              F_RHO = 5, F_P = 6, F_MASS = 7, F_TE = 8
    integer(ip), parameter :: NFIELD = 8

    type :: particles_t
        integer(ip) :: np = 0    !< all particles
        integer(ip) :: nb = 0    !< boundary particles (fixed + moving)
        integer(ip) :: nbf = 0   !< fixed boundary particles
        real(wp), allocatable :: x(:), z(:), u(:), w(:)
        real(wp), allocatable :: rho(:), p(:), mass(:)
        real(wp), allocatable :: te(:)   !< specific thermal energy
        real(wp), allocatable :: cs(:)   !< sound speed
        !> 1 while a particle is inside the domain, 0 once it has left
        integer(ip), allocatable :: iflag(:)
    end type particles_t

contains

    !> Allocate the state of np particles, zeroed.
    pure subroutine particles_alloc(pt, np, nb, nbf)
        type(particles_t), intent(inout) :: pt
        integer(ip), intent(in) :: np, nb, nbf
        pt%np = np
        pt%nb = nb
        pt%nbf = nbf
        allocate (pt%x(np), pt%z(np), pt%u(np), pt%w(np), source=0.0_wp)
        allocate (pt%rho(np), pt%p(np), pt%mass(np), pt%te(np), &
                  pt%cs(np), source=0.0_wp)
        allocate (pt%iflag(np), source=1_ip)
    end subroutine particles_alloc
end module particles
