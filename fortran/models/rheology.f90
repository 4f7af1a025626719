!> Constitutive laws of the granular phase and of the water-sediment
!> interface (model.md sections 2 and 3).
!>
!> mu(I) rheology (GDR MiDi 2004, Jop et al. 2005) regularised as Chauchat &
!> Medale (2014): the apparent dynamic viscosity of a particle is
!>   eta = [mu_s + (mu_2 - mu_s) g / (I0 sqrt(p / (rho_s d^2)) + g)]
!>         * p / sqrt(g^2 + alpha_r^2),
!> g = |gamma_dot| = sqrt(1/2 gamma_ab gamma_ab), p clipped at zero (no
!> tensile strength), and eta capped at a user eta_max (the viscous time
!> step scales as 1/eta_max, so the cap is reported).  This equals
!> mu(I) p / |gamma_dot| with I = |gamma_dot| d / sqrt(p / rho_s): the
!> paper prints the inertial term as I0 sqrt(phi p), which drops d and
!> rho_s and is not dimensionally consistent; model.md's reading is used.
module rheology
    use kinds, only: wp, ip
    implicit none
    private
    public :: granular_t, inertial_number, friction_coefficient, &
              granular_viscosity, harmonic_mean, owen_kinematic_viscosity, &
              strain_rate_magnitude

    !> Parameters of a granular material.
    type :: granular_t
        real(wp) :: mu_s = 0.38_wp     !< static friction coefficient
        real(wp) :: mu_2 = 0.64_wp     !< limiting friction coefficient
        real(wp) :: i0 = 0.279_wp      !< inertial number scale
        real(wp) :: d = 1.0e-3_wp      !< grain diameter (m)
        real(wp) :: rho_s = 2500       !< grain density (kg/m^3)
        real(wp) :: alpha_r = 1.0e-6_wp   !< regularisation (1/s)
        real(wp) :: eta_max = 50       !< cap of the viscosity (Pa s)
    end type granular_t

contains

    !> |gamma_dot| = sqrt(1/2 gamma_ab gamma_ab), gamma = grad u + grad u^T:
    !> sqrt(2 (du/dx)^2 + 2 (dw/dz)^2 + (du/dz + dw/dx)^2).
    elemental real(wp) function strain_rate_magnitude(dudx, dudz, dwdx, &
                                                      dwdz) result(g)
        real(wp), intent(in) :: dudx, dudz, dwdx, dwdz
        g = sqrt(2 * dudx**2 + 2 * dwdz**2 + (dudz + dwdx)**2)
    end function strain_rate_magnitude

    !> Inertial number I = |gamma_dot| d / sqrt(p / rho_s), p clipped at 0
    !> (huge for p = 0).
    elemental real(wp) function inertial_number(m, gamma_dot, p) result(i)
        type(granular_t), intent(in) :: m
        real(wp), intent(in) :: gamma_dot, p
        real(wp) :: pp
        pp = max(p, 0.0_wp)
        if (pp > 0) then
            i = gamma_dot * m%d / sqrt(pp / m%rho_s)
        else
            i = huge(1.0_wp)
        end if
    end function inertial_number

    !> mu(I) = mu_s + (mu_2 - mu_s) / (1 + I0 / I).
    elemental real(wp) function friction_coefficient(m, i) result(mu)
        type(granular_t), intent(in) :: m
        real(wp), intent(in) :: i
        if (i > 0) then
            mu = m%mu_s + (m%mu_2 - m%mu_s) / (1 + m%i0 / i)
        else
            mu = m%mu_s
        end if
    end function friction_coefficient

    !> The regularised apparent viscosity eta_r (Pa s), capped at eta_max.
    elemental real(wp) function granular_viscosity(m, gamma_dot, p) &
        result(eta)
        type(granular_t), intent(in) :: m
        real(wp), intent(in) :: gamma_dot, p
        real(wp) :: pp, mu
        pp = max(p, 0.0_wp)
        mu = m%mu_s + (m%mu_2 - m%mu_s) * gamma_dot &
             / (m%i0 * sqrt(pp / (m%rho_s * m%d * m%d)) + gamma_dot &
                + tiny(1.0_wp))
        eta = min(mu * pp / sqrt(gamma_dot**2 + m%alpha_r**2), m%eta_max)
    end function granular_viscosity

    !> 2 a b / (a + b), zero if either is zero (eq. 17).
    elemental real(wp) function harmonic_mean(a, b) result(h)
        real(wp), intent(in) :: a, b
        if (a + b > 0) then
            h = 2 * a * b / (a + b)
        else
            h = 0
        end if
    end function harmonic_mean

    !> Owen's relation as the seed paper prints it (eq. 18):
    !> nu_mix = nu_water / (1 + C rho_s / rho_w), C the local solid
    !> concentration (eq. 19).
    elemental real(wp) function owen_kinematic_viscosity(nu_water, c, rho_s, &
                                                         rho_w) result(nu)
        real(wp), intent(in) :: nu_water, c, rho_s, rho_w
        nu = nu_water / (1 + c * rho_s / rho_w)
    end function owen_kinematic_viscosity
end module rheology
