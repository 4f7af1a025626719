!> The thread count of the pair sweep, from OpenMP (meson picks this file
!> when the compiler has OpenMP, threads_serial.f90 otherwise: the
!> conditional-compilation sentinel `!$` is also read under -fopenmp-simd,
!> which the serial build keeps, so it cannot tell the two apart).
module threads
    use omp_lib, only: omp_get_max_threads, omp_get_thread_num, &
                       omp_set_num_threads
    use kinds, only: ip
    implicit none
    private
    public :: HAVE_THREADS, max_threads, thread_index, set_max_threads

    logical, parameter :: HAVE_THREADS = .true.

contains

    !> Threads the next parallel region will have.
    integer(ip) function max_threads()
        max_threads = int(omp_get_max_threads(), ip)
    end function max_threads

    !> This thread's number in its parallel region, from 1.
    integer(ip) function thread_index()
        thread_index = int(omp_get_thread_num(), ip) + 1
    end function thread_index

    !> Threads for the parallel regions from now on (n >= 1).
    subroutine set_max_threads(n)
        integer(ip), intent(in) :: n
        call omp_set_num_threads(int(n))
    end subroutine set_max_threads
end module threads
