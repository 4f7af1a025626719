!> The thread count of a core built without OpenMP: one (see
!> threads_openmp.f90).
module threads
    use kinds, only: ip
    implicit none
    private
    public :: HAVE_THREADS, max_threads, thread_index, set_max_threads

    logical, parameter :: HAVE_THREADS = .false.

contains

    integer(ip) function max_threads()
        max_threads = 1
    end function max_threads

    integer(ip) function thread_index()
        thread_index = 1
    end function thread_index

    !> (nothing to set: one thread whatever n is)
    subroutine set_max_threads(n)
        integer(ip), intent(in) :: n
        if (n < 1) return
    end subroutine set_max_threads
end module threads
