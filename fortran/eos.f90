!> Equations of state.
!>
!> Tait (SPHysics2D i_EoS = 1): P = B [(rho/rho0)^gamma - 1] with the sound
!> speed c = c0 (rho/rho0)^3, the value for gamma = 7 that SPHysics2D uses
!> whatever gamma is.  The integer power follows the original, which rounds
!> gamma to the nearest integer.
module eos
    use kinds, only: wp, ip
    implicit none
    private
    public :: eos_t, tait_pressure, tait_sound_speed

    !> Constants of one fluid's equation of state.
    type :: eos_t
        real(wp) :: rho0 = 1000
        real(wp) :: b = 0          !< B = rho0 c0^2 / gamma
        real(wp) :: gamma = 7
        integer(ip) :: i_gamma = 7 !< nint(gamma), the power applied
        real(wp) :: c0 = 0         !< sqrt(gamma B / rho0)
    end type eos_t

contains

    !> Tait pressure of density rho.
    elemental real(wp) function tait_pressure(e, rho) result(p)
        type(eos_t), intent(in) :: e
        real(wp), intent(in) :: rho
        p = e%b * ((rho / e%rho0)**e%i_gamma - 1)
    end function tait_pressure

    !> Sound speed at density rho, c0 (rho/rho0)^3 as SPHysics2D.
    elemental real(wp) function tait_sound_speed(e, rho) result(c)
        type(eos_t), intent(in) :: e
        real(wp), intent(in) :: rho
        c = e%c0 * (rho / e%rho0)**3
    end function tait_sound_speed
end module eos
