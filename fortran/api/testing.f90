!> Probes of the core's formulas for the tests, wrapped by f2py beside
!> `api` (Python: ``_core.testing``): each evaluates one model on given
!> values, with no simulation.
module testing
    use, intrinsic :: iso_c_binding, only: c_int, c_double
    use kinds, only: wp, ip
    use status, only: SPH_OK, SPH_VALUE_ERROR, set_error
    use kernels, only: kernel_t, kernel_init, kernel_w, kernel_f, kernel_valid
    use rheology, only: granular_t, inertial_number, friction_coefficient, &
                        granular_viscosity
    use eos, only: eos_t
    use riemann, only: hllc_state, limit_slopes
    implicit none
    private
    public :: kernel_values, granular_values, riemann_values

contains

    !> W(r) and F(r) = W'(r)/r of kernel `id` for smoothing length h, and
    !> W(0).
    subroutine kernel_values(id, h, n, r, w, f, w0, stat, errmsg)
        integer(c_int), intent(in) :: id, n
        real(c_double), intent(in) :: h
        real(c_double), intent(in) :: r(n)
        real(c_double), intent(out) :: w(n), f(n), w0
        integer(c_int), intent(out) :: stat
        character(len=512), intent(out) :: errmsg
        type(kernel_t) :: k
        errmsg = ''
        stat = SPH_OK
        w = 0; f = 0; w0 = 0
        if (.not. kernel_valid(int(id, ip)) .or. .not. h > 0) then
            call set_error(stat, errmsg, SPH_VALUE_ERROR, &
                           'kernel must be 1, 2, 3 or 5 and h positive')
            return
        end if
        k = kernel_init(int(id, ip), real(h, wp))
        w = kernel_w(k, real(r, wp))
        f = kernel_f(k, real(r, wp))
        w0 = k%w0
    end subroutine kernel_values

    !> mu(I): inertial number, friction coefficient and
    !> apparent viscosity at strain rates g and pressures p.
    subroutine granular_values(n, g, p, mu_s, mu_2, i0, d, rho_s, alpha_r, &
                               eta_max, inertial, mu, eta)
        integer(c_int), intent(in) :: n
        real(c_double), intent(in) :: g(n), p(n)
        real(c_double), intent(in) :: mu_s, mu_2, i0, d, rho_s, alpha_r, eta_max
        real(c_double), intent(out) :: inertial(n), mu(n), eta(n)
        type(granular_t) :: m
        m = granular_t(mu_s, mu_2, i0, d, rho_s, alpha_r, eta_max)
        inertial = inertial_number(m, real(g, wp), real(p, wp))
        mu = friction_coefficient(m, inertial_number(m, real(g, wp), &
                                                     real(p, wp)))
        eta = granular_viscosity(m, real(g, wp), real(p, wp))
    end subroutine granular_values

    !> The pair Riemann solver's state: HLLC between left and
    !> right states (density, normal and tangential velocity, total energy
    !> per volume) on the ray s0, for EOS eos_kind (1 Tait, 2 ideal gas,
    !> 3 Morris) with rho0, B, gamma; and the beta-minmod limited increments
    !> (li, lj) of slopes (a, b) and pair differences d.
    subroutine riemann_values(n, eos_kind, rho0, b, gamma, rl, ul, wl, el, &
                              rr, ur, wr, er, s0, beta, a, bb, d, ra, ua, wa, &
                              ea, li, lj)
        integer(c_int), intent(in) :: n, eos_kind
        real(c_double), intent(in) :: rho0, b, gamma, beta
        real(c_double), intent(in), dimension(n) :: rl, ul, wl, el, rr, ur, &
                                                    wr, er, s0, a, bb, d
        real(c_double), intent(out), dimension(n) :: ra, ua, wa, ea, li, lj
        type(eos_t) :: e
        integer(ip) :: k
        e = eos_t(int(eos_kind, ip), real(rho0, wp), real(b, wp), &
                  real(gamma, wp), nint(gamma), sqrt(gamma * b / rho0))
        do k = 1, n
            call hllc_state(e, rl(k), ul(k), wl(k), el(k), rr(k), ur(k), &
                            wr(k), er(k), s0(k), ra(k), ua(k), wa(k), ea(k))
        end do
        call limit_slopes(real(beta, wp), a, bb, d, li, lj)
    end subroutine riemann_values
end module testing
