!> Approximate Riemann solvers between particle pairs (SPHysics guide 1.10).
!>
!> Each fluid-fluid pair is a one-dimensional Riemann problem along the
!> line from i (left) to j (right).  Its states are the particles' own
!> (first order) or values reconstructed to the pair midpoint from the
!> gradients of the last evaluation and limited by the beta-minmod limiter
!> (MUSCL, Toro 2001 p. 208).  The HLLC solver (Toro) returns the state on
!> the ray moving with the pair's mean velocity; the pair terms use it:
!> - conservative (Vila 1999, iRiemannSolver = 1): fluxes of mass,
!>   momentum and total energy between particle volumes, in the frame of
!>   the mean velocity; the particle volume follows the velocity
!>   divergence, so volumes and masses both evolve (`vila_terms`);
!> - non-conservative (Parshikov et al. 2000, 2): the star pressure replaces
!>   p_i + p_j in the momentum equation, the star velocity u_i and u_j in
!>   the continuity and energy equations (`parshikov_terms`).
!>
!> The star pressure and density for the Tait EOS use the two-rarefaction
!> estimate of the sound speed, for Morris and ideal gas the acoustic
!> (primitive-variable) estimate, as SPHysics2D does.  Shock or rarefaction
!> then sets the left and right wave speeds.
!>
!> Both forms add the laminar viscosity (Lo & Shao) in the same loop.  The
!> original adds it to the conservative form as an acceleration where a
!> momentum rate per volume is summed, which divides it by rho; here it is
!> a momentum rate (times rho_i), so the viscosity of a Vila run is the
!> viscosity of its case file.
module riemann
    use kinds, only: wp, ip
    use eos, only: eos_t, eos_pressure, eos_sound_speed, power, EOS_TAIT, &
                   EOS_IDEAL_GAS, EOS_MORRIS
    implicit none
    private
    public :: riemann_t, RIEMANN_NONE, RIEMANN_VILA, RIEMANN_PARSHIKOV, &
              NSLOPE, limit_slopes, hllc_state, vila_terms, parshikov_terms, &
              cube_root

    integer(ip), parameter :: RIEMANN_NONE = 0
    integer(ip), parameter :: RIEMANN_VILA = 1
    integer(ip), parameter :: RIEMANN_PARSHIKOV = 2
    !> gradients per particle kept for the reconstruction: x and z of four
    !> fields (Vila: rho, rho u, rho w, E; Parshikov: u, w, rho, e)
    integer(ip), parameter :: NSLOPE = 8

    !> What the pair solver needs, fixed at initialisation.
    type :: riemann_t
        integer(ip) :: solver = RIEMANN_NONE
        logical :: tvd = .false.    !< MUSCL reconstruction with the limiter
        real(wp) :: beta = 1        !< beta of the beta-minmod limiter
        type(eos_t) :: eos
    end type riemann_t

contains

    !> Beta-minmod limited increments from particle i and from particle j
    !> to the midpoint, given the unlimited increments a (of i) and b (of j)
    !> and the pair difference d = phi_j - phi_i.  Where the limited slope
    !> would overshoot d, half of d goes to the particle with the steeper
    !> slope and none to the other, so the midpoint values never cross.
    elemental subroutine limit_slopes(beta, a, b, d, li, lj)
        real(wp), intent(in) :: beta, a, b, d
        real(wp), intent(out) :: li, lj
        real(wp) :: s, up, dn
        logical :: rising, over, to_i
        ! (merges, no branches: this runs four times for every pair)
        up = max(0.0_wp, min(beta * a, b), min(a, beta * b))
        dn = min(0.0_wp, max(beta * a, b), max(a, beta * b))
        rising = b > 0
        s = merge(up, dn, rising)
        over = merge(s > d, s < d, rising) .and. abs(s) > 0
        to_i = merge(a > b, a < b, rising)
        li = merge(merge(0.5_wp * d, 0.0_wp, to_i), s, over)
        lj = merge(merge(0.0_wp, 0.5_wp * d, to_i), s, over)
    end subroutine limit_slopes

    !> HLLC state on the ray x/t = s0 of the Riemann problem between the
    !> left and right states (density, normal and tangential velocity, total
    !> energy per volume), all in the pair frame.
    pure subroutine hllc_state(e, rl, ul, wl, el, rr, ur, wr, er, s0, &
                               ra, ua, wa, ea)
        type(eos_t), intent(in) :: e
        real(wp), intent(in) :: rl, ul, wl, el, rr, ur, wr, er, s0
        real(wp), intent(out) :: ra, ua, wa, ea
        real(wp) :: pl, pr, cl, cr, tel, ter, u_star, p_star, rho_star, &
                    c_star, ql, qr, sl, sr, q
        if (e%kind == EOS_TAIT) then
            ! (the EOS written out: this runs for every pair)
            pl = rl / e%rho0; pr = rr / e%rho0
            cl = e%c0 * pl * pl * pl; cr = e%c0 * pr * pr * pr
            pl = e%b * (power(pl, e%i_gamma) - 1)
            pr = e%b * (power(pr, e%i_gamma) - 1)
        else
            tel = el / rl - 0.5_wp * (ul * ul + wl * wl)
            ter = er / rr - 0.5_wp * (ur * ur + wr * wr)
            pl = eos_pressure(e, rl, tel)
            pr = eos_pressure(e, rr, ter)
            cl = eos_sound_speed(e, rl, pl)
            cr = eos_sound_speed(e, rr, pr)
        end if
        rho_star = 0
        select case (e%kind)
        case (EOS_TAIT)
            ! two-rarefaction estimate; c ~ rho^3 for this EOS
            u_star = 0.5_wp * (ul + ur) + (cl - cr) / (e%gamma - 1)
            c_star = 0.5_wp * (cl + cr) + 0.25_wp * (e%gamma - 1) * (ul - ur)
            rho_star = e%rho0 * cube_root(c_star / e%c0)
            p_star = e%b * (power(rho_star / e%rho0, e%i_gamma) - 1)
        case default
            ! acoustic estimate (Morris, ideal gas)
            u_star = (ur * rr * cr + ul * rl * cl - pr + pl) &
                     / (rl * cl + rr * cr)
            p_star = (pr * rl * cl + pl * rr * cr &
                      - rl * cl * rr * cr * (ur - ul)) / (rl * cl + rr * cr)
            if (e%kind == EOS_MORRIS) rho_star = p_star / e%c0**2 + e%rho0
        end select
        ql = shock_factor(e, p_star, rho_star, pl, rl, cl)
        qr = shock_factor(e, p_star, rho_star, pr, rr, cr)
        sl = ul - cl * ql
        sr = ur + cr * qr
        if (sl > s0) then
            ra = rl; ua = ul; wa = wl; ea = el
        else if (u_star >= s0) then
            q = rl * (sl - ul) / (sl - u_star)
            ra = q; ua = u_star; wa = wl
            ea = q * (el / rl + (u_star - ul) * (u_star + pl / (rl * (sl - ul))))
        else if (sr >= s0) then
            q = rr * (sr - ur) / (sr - u_star)
            ra = q; ua = u_star; wa = wr
            ea = q * (er / rr + (u_star - ur) * (u_star + pr / (rr * (sr - ur))))
        else
            ra = rr; ua = ur; wa = wr; ea = er
        end if
    end subroutine hllc_state

    !> Wave-speed factor q of one side of the pair (pressure pk, density
    !> rk, sound speed ck): 1 for a rarefaction, the shock relation of the
    !> EOS for a shock.
    pure real(wp) function shock_factor(e, p_star, rho_star, pk, rk, ck) &
        result(qk)
        type(eos_t), intent(in) :: e
        real(wp), intent(in) :: p_star, rho_star, pk, rk, ck
        real(wp) :: rs, drs
        qk = 1
        if (.not. p_star > pk) return
        if (e%kind == EOS_IDEAL_GAS) then
            rs = rk * (p_star / pk)**(1 / e%gamma)
            qk = sqrt(((pk - p_star) / (rk / rs - 1)) / (e%gamma * pk))
        else
            drs = rk - rho_star
            if (drs > 0) qk = sqrt((rho_star / rk) * (p_star - pk) / drs) / ck
        end if
    end function shock_factor

    !> x^(1/3) for the sound-speed ratios of a weakly compressible fluid:
    !> near 1, r = x^(-1/3) from its Taylor polynomial at 1, refined by two
    !> Newton steps r <- r (4 - x r^3) / 3, which need no division, then
    !> x r^2; round-off for |x - 1| < 0.1, densities within 3 % of rho0
    !> (Taylor error below 2e-5, squared twice), the library's power beyond.
    !> x**(1/3.) was 15 % of a Vila run.
    elemental real(wp) function cube_root(x) result(y)
        real(wp), intent(in) :: x
        real(wp) :: d, r
        d = x - 1
        if (abs(d) < 0.1_wp) then
            r = 1 + d * (-1.0_wp / 3 + d * (2.0_wp / 9 - d * 14.0_wp / 81))
            r = r * (4 - x * r * r * r) * (1.0_wp / 3)
            r = r * (4 - x * r * r * r) * (1.0_wp / 3)
            y = x * r * r
        else
            y = x**(1.0_wp / 3)
        end if
    end function cube_root

    !> Pressure and sound speed of the solver's state: the EOS at its
    !> density and specific internal energy.
    elemental real(wp) function state_pressure(e, ra, ua, wa, ea) result(pa)
        type(eos_t), intent(in) :: e
        real(wp), intent(in) :: ra, ua, wa, ea
        if (e%kind == EOS_TAIT) then
            pa = e%b * (power(ra / e%rho0, e%i_gamma) - 1)
        else
            pa = eos_pressure(e, ra, ea / ra - 0.5_wp * (ua * ua + wa * wa))
        end if
    end function state_pressure

    !> Conservative (Vila) pair terms of sorted particle s and its nbat
    !> fluid neighbours, per volume of the receiving particle: momentum
    !> (ax, az), mass (ar), volume (av) and total energy (ae) rates; the XSPH
    !> sums; the laminar viscosity; with TVD the gradients gs of rho,
    !> rho u, rho w, E for the next evaluation's reconstruction, from the
    !> lagged ones sl.
    subroutine vila_terms(rs, nu, eta2, s, nbat, u, w, rho, en, vol, m, &
                          sl, gs, ax, az, ar, av, ae, ux, wx, jb, dxb, dzb, &
                          rr2b, wb, gxi, gzi, gxj, gzj, acc, acc_v, gs_i, &
                          visc_dt)
        type(riemann_t), intent(in) :: rs
        real(wp), intent(in) :: nu, eta2
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), en(*), vol(*), m(*)
        real(wp), intent(in) :: sl(NSLOPE, *)
        real(wp), intent(inout) :: gs(NSLOPE, *)
        real(wp), intent(inout) :: ax(*), az(*), ar(*), av(*), ae(*), &
                                   ux(*), wx(*)
        integer(ip), intent(in) :: jb(*)
        !> the kernel gradient as s sees it (gxi, gzi) and as j does
        real(wp), intent(in) :: dxb(*), dzb(*), rr2b(*), wb(*), gxi(*), &
                                gzi(*), gxj(*), gzj(*)
        real(wp), intent(inout) :: acc(6), acc_v, gs_i(NSLOPE), visc_dt
        integer(ip) :: k, j
        real(wp) :: ui, wi, rhoi, ei, vi, mi, ri_u, ri_w
        real(wp) :: dux, duz, frx, frz, r_inv, cth, sth, rl, rr, uli, wli, &
                    urj, wrj, el, er, u0, w0, s0, ra, una, wta, ea, ua, wa, &
                    pa, tx, tz, sx, sz, fx1, fx2, fz1, fz2, d2i, d2j, d2v, &
                    rhobar_inv, visc, mjw, miw, lr(2), lu(2), lw(2), le(2), &
                    hx, hz, drho, dru, drw, de, fxj, fzj, visc_i, visc_j
        ui = u(s); wi = w(s); rhoi = rho(s); ei = en(s); vi = vol(s); mi = m(s)
        ri_u = rhoi * ui; ri_w = rhoi * wi
        do k = 1, nbat
            j = jb(k)
            dux = ui - u(j)
            duz = wi - w(j)
            frx = gxi(k); frz = gzi(k); fxj = gxj(k); fzj = gzj(k)
            visc_dt = max(visc_dt, (dxb(k) * dux + dzb(k) * duz) &
                          / (rr2b(k) + eta2))
            drho = rhoi - rho(j)
            dru = ri_u - rho(j) * u(j)
            drw = ri_w - rho(j) * w(j)
            de = ei - en(j)
            ! left (i) and right (j) states at the midpoint
            if (rs%tvd) then
                hx = -0.5_wp * dxb(k); hz = -0.5_wp * dzb(k)
                call limit_slopes(rs%beta, sl(1, s) * hx + sl(2, s) * hz, &
                                  sl(1, j) * hx + sl(2, j) * hz, -drho, &
                                  lr(1), lr(2))
                call limit_slopes(rs%beta, sl(3, s) * hx + sl(4, s) * hz, &
                                  sl(3, j) * hx + sl(4, j) * hz, -dru, &
                                  lu(1), lu(2))
                call limit_slopes(rs%beta, sl(5, s) * hx + sl(6, s) * hz, &
                                  sl(5, j) * hx + sl(6, j) * hz, -drw, &
                                  lw(1), lw(2))
                call limit_slopes(rs%beta, sl(7, s) * hx + sl(8, s) * hz, &
                                  sl(7, j) * hx + sl(8, j) * hz, -de, &
                                  le(1), le(2))
                rl = rhoi + lr(1)
                rr = rho(j) - lr(2)
                uli = ui + lu(1) / rl; wli = wi + lw(1) / rl
                urj = u(j) - lu(2) / rr; wrj = w(j) - lw(2) / rr
                el = ei + le(1)
                er = en(j) - le(2)
            else
                rl = rhoi; rr = rho(j)
                uli = ui; wli = wi; urj = u(j); wrj = w(j)
                el = ei; er = en(j)
            end if
            ! the pair frame: normal from i to j
            r_inv = 1 / sqrt(rr2b(k))
            cth = -dxb(k) * r_inv
            sth = -dzb(k) * r_inv
            u0 = 0.5_wp * (uli + urj)
            w0 = 0.5_wp * (wli + wrj)
            s0 = u0 * cth + w0 * sth
            call hllc_state(rs%eos, rl, uli * cth + wli * sth, &
                            -uli * sth + wli * cth, el, rr, &
                            urj * cth + wrj * sth, -urj * sth + wrj * cth, &
                            er, s0, ra, una, wta, ea)
            ua = una * cth - wta * sth
            wa = una * sth + wta * cth
            pa = state_pressure(rs%eos, ra, ua, wa, ea)
            ! fluxes in the frame of the mean velocity
            fx1 = ra * ua * (ua - u0) + pa
            fx2 = ra * wa * (ua - u0)
            fz1 = ra * ua * (wa - w0)
            fz2 = ra * wa * (wa - w0) + pa
            tx = 2 * vol(j) * frx; tz = 2 * vol(j) * frz
            sx = 2 * vi * fxj; sz = 2 * vi * fzj
            acc(1) = acc(1) - (fx1 * tx + fx2 * tz)
            acc(2) = acc(2) - (fz1 * tx + fz2 * tz)
            ax(j) = ax(j) + (fx1 * sx + fx2 * sz)
            az(j) = az(j) + (fz1 * sx + fz2 * sz)
            d2i = (ua - u0) * sx + (wa - w0) * sz
            d2j = (ua - u0) * tx + (wa - w0) * tz
            acc(3) = acc(3) - ra * d2j
            ar(j) = ar(j) + ra * d2i
            d2v = dux * frx + duz * frz
            acc_v = acc_v - d2v * vol(j)
            av(j) = av(j) - (dux * fxj + duz * fzj) * vi
            acc(6) = acc(6) - (ea * d2j + pa * (ua * tx + wa * tz))
            ae(j) = ae(j) + (ea * d2i + pa * (ua * sx + wa * sz))
            rhobar_inv = 2 / (rhoi + rho(j))
            ! laminar viscosity, as a momentum rate per volume
            visc = 2 * nu * rhobar_inv / (rr2b(k) + eta2)
            visc_i = visc * (dxb(k) * frx + dzb(k) * frz)
            visc_j = visc * (dxb(k) * fxj + dzb(k) * fzj)
            acc(1) = acc(1) + rhoi * m(j) * visc_i * dux
            acc(2) = acc(2) + rhoi * m(j) * visc_i * duz
            ax(j) = ax(j) - rho(j) * mi * visc_j * dux
            az(j) = az(j) - rho(j) * mi * visc_j * duz
            mjw = m(j) * wb(k) * rhobar_inv
            miw = mi * wb(k) * rhobar_inv
            acc(4) = acc(4) - dux * mjw
            acc(5) = acc(5) - duz * mjw
            ux(j) = ux(j) + dux * miw
            wx(j) = wx(j) + duz * miw
            if (rs%tvd) then
                call add_gradients(gs_i, gs(:, j), drho, dru, drw, de, &
                                   vol(j) * frx, vol(j) * frz, vi * fxj, &
                                   vi * fzj)
            end if
        end do
    end subroutine vila_terms

    !> Non-conservative (Parshikov) pair terms of sorted particle s and its
    !> nbat fluid neighbours: accelerations (ax, az), density rates (ar),
    !> thermal energy rates (ae), XSPH sums, laminar viscosity; with TVD the
    !> gradients of u, w, rho, e (next evaluation's) from the lagged ones.
    subroutine parshikov_terms(rs, nu, eta2, s, nbat, u, w, rho, te, vol, m, &
                               sl, gs, ax, az, ar, ae, ux, wx, jb, dxb, dzb, &
                               rr2b, wb, gxi, gzi, gxj, gzj, acc, gs_i, visc_dt)
        type(riemann_t), intent(in) :: rs
        real(wp), intent(in) :: nu, eta2
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), te(*), vol(*), m(*)
        real(wp), intent(in) :: sl(NSLOPE, *)
        real(wp), intent(inout) :: gs(NSLOPE, *)
        real(wp), intent(inout) :: ax(*), az(*), ar(*), ae(*), ux(*), wx(*)
        integer(ip), intent(in) :: jb(*)
        !> the kernel gradient as s sees it (gxi, gzi) and as j does
        real(wp), intent(in) :: dxb(*), dzb(*), rr2b(*), wb(*), gxi(*), &
                                gzi(*), gxj(*), gzj(*)
        real(wp), intent(inout) :: acc(6), gs_i(NSLOPE), visc_dt
        integer(ip) :: k, j
        real(wp) :: ui, wi, rhoi, tei, vi, mi
        real(wp) :: dux, duz, frx, frz, r_inv, cth, sth, rl, rr, uli, wli, &
                    urj, wrj, tl, tr, s0, ra, una, wta, ea, ua, wa, pa, tx, &
                    tz, sx, sz, d2i, d2j, rhobar_inv, visc, mjw, miw, lr(2), &
                    lu(2), lw(2), le(2), hx, hz, drho, dte, uln, wlt, urn, wrt, &
                    fxj, fzj, visc_i, visc_j
        ui = u(s); wi = w(s); rhoi = rho(s); tei = te(s); vi = vol(s); mi = m(s)
        do k = 1, nbat
            j = jb(k)
            dux = ui - u(j)
            duz = wi - w(j)
            frx = gxi(k); frz = gzi(k); fxj = gxj(k); fzj = gzj(k)
            visc_dt = max(visc_dt, (dxb(k) * dux + dzb(k) * duz) &
                          / (rr2b(k) + eta2))
            drho = rhoi - rho(j)
            dte = tei - te(j)
            if (rs%tvd) then
                hx = -0.5_wp * dxb(k); hz = -0.5_wp * dzb(k)
                call limit_slopes(rs%beta, sl(1, s) * hx + sl(2, s) * hz, &
                                  sl(1, j) * hx + sl(2, j) * hz, -dux, &
                                  lu(1), lu(2))
                call limit_slopes(rs%beta, sl(3, s) * hx + sl(4, s) * hz, &
                                  sl(3, j) * hx + sl(4, j) * hz, -duz, &
                                  lw(1), lw(2))
                call limit_slopes(rs%beta, sl(5, s) * hx + sl(6, s) * hz, &
                                  sl(5, j) * hx + sl(6, j) * hz, -drho, &
                                  lr(1), lr(2))
                call limit_slopes(rs%beta, sl(7, s) * hx + sl(8, s) * hz, &
                                  sl(7, j) * hx + sl(8, j) * hz, -dte, &
                                  le(1), le(2))
                rl = rhoi + lr(1); rr = rho(j) - lr(2)
                uli = ui + lu(1); wli = wi + lw(1)
                urj = u(j) - lu(2); wrj = w(j) - lw(2)
                tl = tei + le(1); tr = te(j) - le(2)
            else
                rl = rhoi; rr = rho(j)
                uli = ui; wli = wi; urj = u(j); wrj = w(j)
                tl = tei; tr = te(j)
            end if
            r_inv = 1 / sqrt(rr2b(k))
            cth = -dxb(k) * r_inv
            sth = -dzb(k) * r_inv
            uln = uli * cth + wli * sth; wlt = -uli * sth + wli * cth
            urn = urj * cth + wrj * sth; wrt = -urj * sth + wrj * cth
            s0 = 0.5_wp * (uli + urj) * cth + 0.5_wp * (wli + wrj) * sth
            call hllc_state(rs%eos, rl, uln, wlt, &
                            rl * (tl + 0.5_wp * (uln * uln + wlt * wlt)), rr, &
                            urn, wrt, &
                            rr * (tr + 0.5_wp * (urn * urn + wrt * wrt)), s0, &
                            ra, una, wta, ea)
            ua = una * cth - wta * sth
            wa = una * sth + wta * cth
            pa = state_pressure(rs%eos, ra, ua, wa, ea)
            tx = 2 * vol(j) * frx; tz = 2 * vol(j) * frz
            sx = 2 * vi * fxj; sz = 2 * vi * fzj
            acc(1) = acc(1) - pa * tx / rhoi
            acc(2) = acc(2) - pa * tz / rhoi
            ax(j) = ax(j) + pa * sx / rho(j)
            az(j) = az(j) + pa * sz / rho(j)
            d2i = (ua - u(j)) * sx + (wa - w(j)) * sz
            d2j = (ua - ui) * tx + (wa - wi) * tz
            acc(3) = acc(3) - rhoi * d2j
            ar(j) = ar(j) + rho(j) * d2i
            acc(6) = acc(6) - pa * d2j / rhoi
            ae(j) = ae(j) + pa * d2i / rho(j)
            rhobar_inv = 2 / (rhoi + rho(j))
            visc = 2 * nu * rhobar_inv / (rr2b(k) + eta2)
            visc_i = visc * (dxb(k) * frx + dzb(k) * frz)
            visc_j = visc * (dxb(k) * fxj + dzb(k) * fzj)
            acc(1) = acc(1) + m(j) * visc_i * dux
            acc(2) = acc(2) + m(j) * visc_i * duz
            ax(j) = ax(j) - mi * visc_j * dux
            az(j) = az(j) - mi * visc_j * duz
            mjw = m(j) * wb(k) * rhobar_inv
            miw = mi * wb(k) * rhobar_inv
            acc(4) = acc(4) - dux * mjw
            acc(5) = acc(5) - duz * mjw
            ux(j) = ux(j) + dux * miw
            wx(j) = wx(j) + duz * miw
            if (rs%tvd) then
                call add_gradients(gs_i, gs(:, j), dux, duz, drho, dte, &
                                   vol(j) * frx, vol(j) * frz, vi * fxj, &
                                   vi * fzj)
            end if
        end do
    end subroutine parshikov_terms

    !> SPH gradients of four fields from one pair: g_i -= d V_j grad W,
    !> g_j -= d V_i grad W, with d = phi_i - phi_j (both signs agree since
    !> grad_j W = -grad_i W and d changes sign).
    pure subroutine add_gradients(gi, gj, d1, d2, d3, d4, vjx, vjz, vix, viz)
        real(wp), intent(inout) :: gi(NSLOPE), gj(NSLOPE)
        real(wp), intent(in) :: d1, d2, d3, d4, vjx, vjz, vix, viz
        gi = gi - [d1 * vjx, d1 * vjz, d2 * vjx, d2 * vjz, d3 * vjx, &
                   d3 * vjz, d4 * vjx, d4 * vjz]
        gj = gj - [d1 * vix, d1 * viz, d2 * vix, d2 * viz, d3 * vix, &
                   d3 * viz, d4 * vix, d4 * viz]
    end subroutine add_gradients
end module riemann
