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
              NSLOPE, VILA_SCRATCH, limit_slopes, hllc_state, vila_terms, &
              parshikov_terms, cube_root

    integer(ip), parameter :: RIEMANN_NONE = 0
    integer(ip), parameter :: RIEMANN_VILA = 1
    integer(ip), parameter :: RIEMANN_PARSHIKOV = 2
    !> gradients per particle kept for the reconstruction: x and z of four
    !> fields (Vila: rho, rho u, rho w, E; Parshikov: u, w, rho, e)
    integer(ip), parameter :: NSLOPE = 8
    !> columns of the batch scratch `vila_terms` takes
    integer(ip), parameter :: VILA_SCRATCH = 26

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
        real(wp) :: ab(1), bb(1)
        ab(1) = a; bb(1) = b
        call limit_batch(beta, 1_ip, ab, bb, [d])
        li = ab(1); lj = bb(1)
    end subroutine limit_slopes

    !> `limit_slopes` over n entries (a SIMD loop): a, b become the limited
    !> increments li, lj.  (Vila's pair loop calls this over its batch:
    !> `limit_slopes` called per pair and field stayed a call, the public
    !> procedures of a shared library being interposable, which kept that
    !> loop scalar, 15 % of Case7.)
    pure subroutine limit_batch(beta, n, a, b, d)
        real(wp), intent(in) :: beta
        integer(ip), intent(in) :: n
        real(wp), intent(inout) :: a(n), b(n)
        real(wp), intent(in) :: d(n)
        integer(ip) :: k
        real(wp) :: s, up, dn, ak, bk, dk, over, to_i, lk
        ! (merges of plain operands and no logicals, no branches: this
        ! runs four times for every pair; over > 0 where the limited slope
        ! would overshoot d, to_i > 0 where a is the steeper)
        !$omp simd private(s, up, dn, ak, bk, dk, over, to_i, lk)
        do k = 1, n
            ak = a(k); bk = b(k); dk = d(k)
            up = max(0.0_wp, min(beta * ak, bk), min(ak, beta * bk))
            dn = min(0.0_wp, max(beta * ak, bk), max(ak, beta * bk))
            s = merge(up, dn, bk > 0)
            over = min(merge(s - dk, dk - s, bk > 0), abs(s))
            to_i = merge(ak - bk, bk - ak, bk > 0)
            lk = merge(0.5_wp * dk, 0.0_wp, to_i > 0)
            a(k) = merge(lk, s, over > 0)
            lk = merge(0.0_wp, 0.5_wp * dk, to_i > 0)
            b(k) = merge(lk, s, over > 0)
        end do
    end subroutine limit_batch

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
    !>
    !> Three passes over the batch, each a SIMD loop: the left and right
    !> states at the pair midpoints, the solver's state on each pair's ray
    !> (the Tait EOS of water written out; other EOS, and the rare pairs far
    !> from rho0, by the scalar `hllc_state`), and the sums.
    subroutine vila_terms(rs, nu, eta2, s, nbat, u, w, rho, en, vol, m, &
                          sl, gs, ax, az, ar, av, ae, ux, wx, jb, dxb, dzb, &
                          rr2b, wb, gxi, gzi, gxj, gzj, acc, acc_v, gs_i, &
                          visc_dt, buf)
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
        !> scratch of the batch (the caller's: an automatic array here is a
        !> heap allocation per particle, 14 % of the time): the midpoint
        !> states (left = s, right = j), then the solver's state
        real(wp), intent(inout), target :: buf(nbat, VILA_SCRATCH)
        real(wp), pointer, contiguous :: rl(:), rr(:), ulx(:), ulz(:), &
            urx(:), urz(:), el(:), er(:), ra(:), uax(:), uaz(:), ea(:), pa(:), &
            far(:)
        !> TVD: each field's increments and differences, then the limited
        !> increments (columns: rho, rho u, rho w, E)
        real(wp), pointer, contiguous :: ta(:, :), tb(:, :), td(:, :)
        integer(ip) :: k, j
        real(wp) :: ui, wi, rhoi, ei, vi, mi, ri_u, ri_w, hx, hz, r_inv, &
                    cth, sth, una, wta, ra_k, ea_k, inv_l, inv_r
        rl => buf(:, 1); rr => buf(:, 2); ulx => buf(:, 3); ulz => buf(:, 4)
        urx => buf(:, 5); urz => buf(:, 6); el => buf(:, 7); er => buf(:, 8)
        ra => buf(:, 9); uax => buf(:, 10); uaz => buf(:, 11)
        ea => buf(:, 12); pa => buf(:, 13); far => buf(:, 14)
        ta => buf(:, 15:18); tb => buf(:, 19:22); td => buf(:, 23:26)
        ui = u(s); wi = w(s); rhoi = rho(s); ei = en(s); vi = vol(s); mi = m(s)
        ri_u = rhoi * ui; ri_w = rhoi * wi
        ! ---- the states at the pair midpoints ----
        if (rs%tvd) then
            ! three SIMD passes: each field's increments a (of s), b (of
            ! j) and difference d; the limiter over the four fields at
            ! once (its body written once, inlined: called per field it
            ! stayed a call and kept the loop scalar); the midpoint states
            !$omp simd private(j, hx, hz)
            do k = 1, nbat
                j = jb(k)
                hx = -0.5_wp * dxb(k); hz = -0.5_wp * dzb(k)
                ta(k, 1) = sl(1, s) * hx + sl(2, s) * hz
                tb(k, 1) = sl(1, j) * hx + sl(2, j) * hz
                td(k, 1) = rho(j) - rhoi
                ta(k, 2) = sl(3, s) * hx + sl(4, s) * hz
                tb(k, 2) = sl(3, j) * hx + sl(4, j) * hz
                td(k, 2) = rho(j) * u(j) - ri_u
                ta(k, 3) = sl(5, s) * hx + sl(6, s) * hz
                tb(k, 3) = sl(5, j) * hx + sl(6, j) * hz
                td(k, 3) = rho(j) * w(j) - ri_w
                ta(k, 4) = sl(7, s) * hx + sl(8, s) * hz
                tb(k, 4) = sl(7, j) * hx + sl(8, j) * hz
                td(k, 4) = en(j) - ei
            end do
            call limit_batch(rs%beta, 4 * nbat, ta, tb, td)
            !$omp simd private(j, inv_l, inv_r)
            do k = 1, nbat
                j = jb(k)
                rl(k) = rhoi + ta(k, 1)
                rr(k) = rho(j) - tb(k, 1)
                inv_l = 1 / rl(k); inv_r = 1 / rr(k)
                ulx(k) = ui + ta(k, 2) * inv_l; ulz(k) = wi + ta(k, 3) * inv_l
                urx(k) = u(j) - tb(k, 2) * inv_r
                urz(k) = w(j) - tb(k, 3) * inv_r
                el(k) = ei + ta(k, 4)
                er(k) = en(j) - tb(k, 4)
            end do
        else
            !$omp simd private(j)
            do k = 1, nbat
                j = jb(k)
                rl(k) = rhoi; rr(k) = rho(j)
                ulx(k) = ui; ulz(k) = wi; urx(k) = u(j); urz(k) = w(j)
                el(k) = ei; er(k) = en(j)
            end do
        end if
        ! ---- the solver's state on each pair's ray ----
        if (rs%eos%kind == EOS_TAIT .and. rs%eos%i_gamma == 7) then
            call tait_states(rs%eos, nbat, dxb, dzb, rr2b, rl, rr, ulx, ulz, &
                             urx, urz, el, er, ra, uax, uaz, ea, pa, far)
        else
            far(1:nbat) = 1
        end if
        do k = 1, nbat
            if (far(k) == 0) cycle
            ! the pair frame: normal from i to j
            r_inv = 1 / sqrt(rr2b(k))
            cth = -dxb(k) * r_inv
            sth = -dzb(k) * r_inv
            call hllc_state(rs%eos, rl(k), ulx(k) * cth + ulz(k) * sth, &
                            -ulx(k) * sth + ulz(k) * cth, el(k), rr(k), &
                            urx(k) * cth + urz(k) * sth, &
                            -urx(k) * sth + urz(k) * cth, er(k), &
                            0.5_wp * ((ulx(k) + urx(k)) * cth &
                                      + (ulz(k) + urz(k)) * sth), &
                            ra_k, una, wta, ea_k)
            ra(k) = ra_k; ea(k) = ea_k
            uax(k) = una * cth - wta * sth
            uaz(k) = una * sth + wta * cth
            pa(k) = state_pressure(rs%eos, ra_k, uax(k), uaz(k), ea_k)
        end do
        call vila_sums(nu, eta2, s, nbat, u, w, rho, vol, m, ax, az, ar, av, &
                       ae, ux, wx, jb, dxb, dzb, rr2b, wb, gxi, gzi, gxj, gzj, &
                       ulx, ulz, urx, urz, ra, uax, uaz, ea, pa, acc, acc_v, &
                       visc_dt)
        if (rs%tvd) call vila_gradients(s, nbat, u, w, rho, en, vol, gs, jb, &
                                        gxi, gzi, gxj, gzj, gs_i)
    end subroutine vila_terms

    !> The HLLC state on each pair's ray for the Tait EOS with gamma = 7,
    !> as `hllc_state` computes it, without branches (a SIMD loop).  `far`
    !> (1, else 0) marks the pairs whose star sound speed is not within 10 %
    !> of c0,
    !> which the caller gives to `hllc_state` (the cube root here is a
    !> series about 1).
    subroutine tait_states(e, nbat, dxb, dzb, rr2b, rl, rr, ulx, ulz, urx, &
                           urz, el, er, ra, uax, uaz, ea, pa, far)
        type(eos_t), intent(in) :: e
        integer(ip), intent(in) :: nbat
        real(wp), intent(in) :: dxb(*), dzb(*), rr2b(*), rl(*), rr(*), &
                                ulx(*), ulz(*), urx(*), urz(*), el(*), er(*)
        real(wp), intent(out) :: ra(*), uax(*), uaz(*), ea(*), pa(*), far(*)
        integer(ip) :: k
        real(wp) :: r_inv, cth, sth, ul, wl, ur, wr, s0, xl, xr, cl, cr, pl, &
                    pr, u_star, c_star, x, d, y, rho_star, p_star, ql, qr, &
                    sl_, sr_, una, wta, x2, rk, uk, ek, pk, sk, qs, es, &
                    inv_rho0, inv_c0, inv_gm1
        real(wp) :: left, star, use_l
        ! (divisions by the constants as products with their inverses, and
        ! the star state of only the side the ray sees: 5 divisions per
        ! pair instead of 16, the same values to round-off)
        inv_rho0 = 1 / e%rho0
        inv_c0 = 1 / e%c0
        inv_gm1 = 1 / (e%gamma - 1)
        !$omp simd private(r_inv, cth, sth, ul, wl, ur, wr, s0, xl, xr, cl, &
        !$omp& cr, pl, pr, u_star, c_star, x, d, y, rho_star, p_star, ql, qr, &
        !$omp& sl_, sr_, una, wta, x2, rk, uk, ek, pk, sk, qs, es, left, &
        !$omp& star, use_l)
        do k = 1, nbat
            r_inv = 1 / sqrt(rr2b(k))
            cth = -dxb(k) * r_inv
            sth = -dzb(k) * r_inv
            ul = ulx(k) * cth + ulz(k) * sth
            wl = -ulx(k) * sth + ulz(k) * cth
            ur = urx(k) * cth + urz(k) * sth
            wr = -urx(k) * sth + urz(k) * cth
            s0 = 0.5_wp * ((ulx(k) + urx(k)) * cth + (ulz(k) + urz(k)) * sth)
            xl = rl(k) * inv_rho0; xr = rr(k) * inv_rho0
            cl = e%c0 * xl * xl * xl; cr = e%c0 * xr * xr * xr
            x2 = xl * xl; pl = e%b * (x2 * x2 * x2 * xl - 1)
            x2 = xr * xr; pr = e%b * (x2 * x2 * x2 * xr - 1)
            u_star = 0.5_wp * (ul + ur) + (cl - cr) * inv_gm1
            c_star = 0.5_wp * (cl + cr) + 0.25_wp * (e%gamma - 1) * (ul - ur)
            ! (c_star / c0)^(1/3) as `cube_root` near 1
            x = c_star * inv_c0
            d = x - 1
            far(k) = merge(0.0_wp, 1.0_wp, abs(d) < 0.1_wp)
            y = 1 + d * (-1.0_wp / 3 + d * (2.0_wp / 9 - d * 14.0_wp / 81))
            y = y * (4 - x * y * y * y) * (1.0_wp / 3)
            y = y * (4 - x * y * y * y) * (1.0_wp / 3)
            x2 = x * y * y
            rho_star = e%rho0 * x2
            p_star = e%b * (x2 * x2 * x2 * x2 * x2 * x2 * x2 - 1)
            ! shock factors (`shock_factor`)
            ql = merge(sqrt(rho_star * (p_star - pl) &
                            / (rl(k) * max(rl(k) - rho_star, tiny(1.0_wp)) &
                               * cl * cl)), &
                       1.0_wp, p_star > pl .and. rl(k) - rho_star > 0)
            qr = merge(sqrt(rho_star * (p_star - pr) &
                            / (rr(k) * max(rr(k) - rho_star, tiny(1.0_wp)) &
                               * cr * cr)), &
                       1.0_wp, p_star > pr .and. rr(k) - rho_star > 0)
            sl_ = ul - cl * ql
            sr_ = ur + cr * qr
            ! 1 or 0 (logicals here kept gcc from vectorising the loop):
            ! the ray sees the left side, and its star state
            left = merge(1.0_wp, 0.0_wp, sl_ > s0)
            use_l = max(left, merge(1.0_wp, 0.0_wp, u_star >= s0))
            star = (1 - left) * max(use_l, merge(1.0_wp, 0.0_wp, sr_ >= s0))
            rk = merge(rl(k), rr(k), use_l > 0)
            uk = merge(ul, ur, use_l > 0)
            ek = merge(el(k), er(k), use_l > 0)
            pk = merge(pl, pr, use_l > 0)
            sk = merge(sl_, sr_, use_l > 0)
            qs = rk * (sk - uk) / (sk - u_star)
            es = qs * (ek * (sk - uk) + (u_star - uk) &
                       * (u_star * rk * (sk - uk) + pk)) / (rk * (sk - uk))
            ra(k) = merge(qs, rk, star > 0)
            ea(k) = merge(es, ek, star > 0)
            una = merge(u_star, uk, star > 0)
            wta = merge(wl, wr, use_l > 0)
            uax(k) = una * cth - wta * sth
            uaz(k) = una * sth + wta * cth
            x2 = ra(k) * inv_rho0
            pa(k) = e%b * (x2 * x2 * x2 * x2 * x2 * x2 * x2 - 1)
        end do
    end subroutine tait_states

    !> The sums of Vila's form from the solver's states (scalar: it updates
    !> the neighbours' sums, see `pair_loops.inc`).
    subroutine vila_sums(nu, eta2, s, nbat, u, w, rho, vol, m, ax, az, ar, &
                         av, ae, ux, wx, jb, dxb, dzb, rr2b, wb, gxi, gzi, &
                         gxj, gzj, ulx, ulz, urx, urz, ra, uax, uaz, ea, pa, &
                         acc, acc_v, visc_dt)
        real(wp), intent(in) :: nu, eta2
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), vol(*), m(*)
        real(wp), intent(inout) :: ax(*), az(*), ar(*), av(*), ae(*), &
                                   ux(*), wx(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: dxb(*), dzb(*), rr2b(*), wb(*), gxi(*), &
                                gzi(*), gxj(*), gzj(*), ulx(*), ulz(*), &
                                urx(*), urz(*), ra(*), uax(*), uaz(*), ea(*), &
                                pa(*)
        real(wp), intent(inout) :: acc(6), acc_v, visc_dt
        integer(ip) :: k, j
        real(wp) :: ui, wi, rhoi, vi, mi, axi, azi, ari, uxi, wxi, aei, avi, &
                    vdt, dux, duz, u0, w0, fx1, fx2, fz1, fz2, tx, tz, sx, sz, &
                    d2i, d2j, rhobar_inv, visc, visc_i, visc_j, mjw, miw, &
                    inv_r2
        ui = u(s); wi = w(s); rhoi = rho(s); vi = vol(s); mi = m(s)
        axi = 0; azi = 0; ari = 0; uxi = 0; wxi = 0; aei = 0; avi = 0
        vdt = visc_dt
        do k = 1, nbat
            j = jb(k)
            dux = ui - u(j)
            duz = wi - w(j)
            inv_r2 = 1 / (rr2b(k) + eta2)
            vdt = max(vdt, (dxb(k) * dux + dzb(k) * duz) * inv_r2)
            ! fluxes in the frame of the mean velocity
            u0 = 0.5_wp * (ulx(k) + urx(k))
            w0 = 0.5_wp * (ulz(k) + urz(k))
            fx1 = ra(k) * uax(k) * (uax(k) - u0) + pa(k)
            fx2 = ra(k) * uaz(k) * (uax(k) - u0)
            fz1 = ra(k) * uax(k) * (uaz(k) - w0)
            fz2 = ra(k) * uaz(k) * (uaz(k) - w0) + pa(k)
            tx = 2 * vol(j) * gxi(k); tz = 2 * vol(j) * gzi(k)
            sx = 2 * vi * gxj(k); sz = 2 * vi * gzj(k)
            axi = axi - (fx1 * tx + fx2 * tz)
            azi = azi - (fz1 * tx + fz2 * tz)
            ax(j) = ax(j) + (fx1 * sx + fx2 * sz)
            az(j) = az(j) + (fz1 * sx + fz2 * sz)
            d2i = (uax(k) - u0) * sx + (uaz(k) - w0) * sz
            d2j = (uax(k) - u0) * tx + (uaz(k) - w0) * tz
            ari = ari - ra(k) * d2j
            ar(j) = ar(j) + ra(k) * d2i
            avi = avi - (dux * gxi(k) + duz * gzi(k)) * vol(j)
            av(j) = av(j) - (dux * gxj(k) + duz * gzj(k)) * vi
            aei = aei - (ea(k) * d2j + pa(k) * (uax(k) * tx + uaz(k) * tz))
            ae(j) = ae(j) + (ea(k) * d2i + pa(k) * (uax(k) * sx + uaz(k) * sz))
            rhobar_inv = 2 / (rhoi + rho(j))
            ! laminar viscosity, as a momentum rate per volume
            visc = 2 * nu * rhobar_inv * inv_r2
            visc_i = visc * (dxb(k) * gxi(k) + dzb(k) * gzi(k))
            visc_j = visc * (dxb(k) * gxj(k) + dzb(k) * gzj(k))
            axi = axi + rhoi * m(j) * visc_i * dux
            azi = azi + rhoi * m(j) * visc_i * duz
            ax(j) = ax(j) - rho(j) * mi * visc_j * dux
            az(j) = az(j) - rho(j) * mi * visc_j * duz
            mjw = m(j) * wb(k) * rhobar_inv
            miw = mi * wb(k) * rhobar_inv
            uxi = uxi - dux * mjw
            wxi = wxi - duz * mjw
            ux(j) = ux(j) + dux * miw
            wx(j) = wx(j) + duz * miw
        end do
        acc = acc + [axi, azi, ari, uxi, wxi, aei]
        acc_v = acc_v + avi
        visc_dt = vdt
    end subroutine vila_sums

    !> The TVD gradients of rho, rho u, rho w, E of Vila's form (next
    !> evaluation's), both sides of each pair (scalar, as `vila_sums`).
    subroutine vila_gradients(s, nbat, u, w, rho, en, vol, gs, jb, gxi, gzi, &
                              gxj, gzj, gs_i)
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), en(*), vol(*)
        real(wp), intent(inout) :: gs(NSLOPE, *)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: gxi(*), gzi(*), gxj(*), gzj(*)
        real(wp), intent(inout) :: gs_i(NSLOPE)
        integer(ip) :: k, j
        real(wp) :: g1, g2, g3, g4, g5, g6, g7, g8, d1, d2, d3, d4, vjx, vjz, &
                    vix, viz, vi
        vi = vol(s)
        g1 = 0; g2 = 0; g3 = 0; g4 = 0; g5 = 0; g6 = 0; g7 = 0; g8 = 0
        do k = 1, nbat
            j = jb(k)
            d1 = rho(s) - rho(j)
            d2 = rho(s) * u(s) - rho(j) * u(j)
            d3 = rho(s) * w(s) - rho(j) * w(j)
            d4 = en(s) - en(j)
            vjx = vol(j) * gxi(k); vjz = vol(j) * gzi(k)
            vix = vi * gxj(k); viz = vi * gzj(k)
            g1 = g1 - d1 * vjx; g2 = g2 - d1 * vjz
            g3 = g3 - d2 * vjx; g4 = g4 - d2 * vjz
            g5 = g5 - d3 * vjx; g6 = g6 - d3 * vjz
            g7 = g7 - d4 * vjx; g8 = g8 - d4 * vjz
            gs(1, j) = gs(1, j) - d1 * vix; gs(2, j) = gs(2, j) - d1 * viz
            gs(3, j) = gs(3, j) - d2 * vix; gs(4, j) = gs(4, j) - d2 * viz
            gs(5, j) = gs(5, j) - d3 * vix; gs(6, j) = gs(6, j) - d3 * viz
            gs(7, j) = gs(7, j) - d4 * vix; gs(8, j) = gs(8, j) - d4 * viz
        end do
        gs_i = gs_i + [g1, g2, g3, g4, g5, g6, g7, g8]
    end subroutine vila_gradients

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
