!> Equations of state.
!>
!> Tait (SPHysics2D i_EoS = 1): P = B [(rho/rho0)^gamma - 1] with the sound
!> speed c = c0 (rho/rho0)^3, the value for gamma = 7 that SPHysics2D uses
!> whatever gamma is.  The integer power follows the original, which rounds
!> gamma to the nearest integer.
!>
!> Ideal gas (2): P = rho (gamma - 1) e, c = sqrt(gamma P / rho).
!> Morris (3): P = c0^2 (rho - rho0), c = c0.  The original computes c0
!> only for Tait, so its Morris runs had c0 = 0, no pressure at all, and the
!> fluid fell through the floor; here c0 = sqrt(gamma B / rho0) as for Tait.
module eos
    use kinds, only: wp, ip
    implicit none
    private
    public :: eos_t, tait_pressure, tait_sound_speed, eos_pressure, &
              eos_sound_speed, power, EOS_TAIT, EOS_IDEAL_GAS, EOS_MORRIS

    integer(ip), parameter :: EOS_TAIT = 1, EOS_IDEAL_GAS = 2, EOS_MORRIS = 3

    !> Constants of one fluid's equation of state.
    type :: eos_t
        integer(ip) :: kind = EOS_TAIT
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
        p = e%b * (power(rho / e%rho0, e%i_gamma) - 1)
    end function tait_pressure

    !> x**n, with the exponent 7 of water multiplied out (x**n with a
    !> variable n is a library call in the pair loop of the Riemann solvers).
    elemental real(wp) function power(x, n) result(y)
        real(wp), intent(in) :: x
        integer(ip), intent(in) :: n
        real(wp) :: x2
        if (n == 7) then
            x2 = x * x
            y = x2 * x2 * x2 * x
        else
            y = x**n
        end if
    end function power

    !> Sound speed at density rho, c0 (rho/rho0)^3 as SPHysics2D.
    elemental real(wp) function tait_sound_speed(e, rho) result(c)
        type(eos_t), intent(in) :: e
        real(wp), intent(in) :: rho
        c = e%c0 * (rho / e%rho0)**3
    end function tait_sound_speed

    !> Pressure of the chosen equation at density rho, specific energy e.
    elemental real(wp) function eos_pressure(e, rho, te) result(p)
        type(eos_t), intent(in) :: e
        real(wp), intent(in) :: rho, te
        select case (e%kind)
        case (EOS_IDEAL_GAS)
            p = rho * (e%gamma - 1) * te
        case (EOS_MORRIS)
            p = e%c0**2 * (rho - e%rho0)
        case default
            p = e%b * (power(rho / e%rho0, e%i_gamma) - 1)
        end select
    end function eos_pressure

    !> Sound speed of the chosen equation.
    elemental real(wp) function eos_sound_speed(e, rho, p) result(c)
        type(eos_t), intent(in) :: e
        real(wp), intent(in) :: rho, p
        select case (e%kind)
        case (EOS_IDEAL_GAS)
            c = sqrt(max(e%gamma * p / rho, 0.0_wp))
        case (EOS_MORRIS)
            c = e%c0
        case default
            c = e%c0 * (rho / e%rho0)**3
        end select
    end function eos_sound_speed
end module eos
