!> Real and integer kinds used everywhere in the core.
!>
!> The core computes in double precision throughout.  SPHysics2D computes in
!> single precision (REAL*4) with an option for REAL*8 positions; a double
!> core reproduces both builds to their own round-off (about 1e-6 relative
!> for the single build), which is what the comparison tests check.
module kinds
    use, intrinsic :: iso_fortran_env, only: real64, int32, int64
    implicit none
    private
    public :: wp, ip, i8

    !> Working real kind of the core.
    integer, parameter :: wp = real64
    !> Default integer kind.
    integer, parameter :: ip = int32
    !> Long integer kind (step counters).
    integer, parameter :: i8 = int64
end module kinds
