!> Status codes and the error record passed back to Python.
!>
!> The core never stops: a failing routine sets `stat` to one of the codes
!> below and writes a message; the `api` module hands both to Python, which
!> raises an exception.
module status
    use kinds, only: ip
    implicit none
    private
    public :: SPH_OK, SPH_VALUE_ERROR, SPH_STATE_ERROR, SPH_BLOWUP, &
              SPH_LIMIT, errmsg_len, set_error

    integer(ip), parameter :: SPH_OK = 0           !< success
    integer(ip), parameter :: SPH_VALUE_ERROR = 1  !< bad input value
    integer(ip), parameter :: SPH_STATE_ERROR = 2  !< call out of order
    integer(ip), parameter :: SPH_BLOWUP = 3       !< a runtime guard fired
    integer(ip), parameter :: SPH_LIMIT = 4        !< a resource limit hit
    integer, parameter :: errmsg_len = 512         !< length of messages

contains

    !> Record an error: code and message.
    pure subroutine set_error(stat, errmsg, code, msg)
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip), intent(in) :: code
        character(len=*), intent(in) :: msg
        stat = code
        errmsg = msg
    end subroutine set_error
end module status
