!> The pair loops: for sorted particle s and the nbat neighbours of its
!> batch, each loop adds the pair terms of one kind of scene
!> (`terms/pair_terms.inc`) to both sides' sums.
!>
!> Included in the `contains` part of module `sweep` (`sweep.f90`): in the
!> same object file as `sweep_particle`, gfortran inlines the loops it calls
!> once (about 4 % of a water scene's time against a call with some thirty
!> arguments), and the terms into the loops.
!>
!> Each kind of scene has one loop that does the pressure, continuity,
!> energy and XSPH terms together with the physics of that kind: each
!> pair's loads of its neighbour's fields and updates of its neighbour's
!> sums, not its arithmetic, set a loop's cost (docs/design.md, "Fused pair
!> loops"), so a scene's terms share one pass.  The loops that update the
!> neighbours' sums are scalar on purpose: the plain loops run 7-19 %
!> faster on Zen 5 than as `omp simd` loops with AVX-512 gathers and
!> scatters ("Scalar pair loops" there).  The batch's
!> kernel, gradients and the passes without updates of neighbours stay
!> SIMD.  The loops take plain array arguments: through derived-type
!> components gfortran reloads the array descriptors inside the loop.
!> Each returns particle s's own sums in acc (ax, az, ar, ux, wx, ate) and
!> updates the neighbours' in the arrays.

    !> Pressure (with the tensile term), continuity, XSPH, thermal energy
    !> and Monaghan's artificial viscosity: SPHysics' water.  rt: each
    !> particle's tensile coefficient, read only for kernels with the
    !> correction.
    subroutine water_loop(fp, s, nbat, u, w, rho, pr, rt, m, cs, ax, az, ar, &
                          ux, wx, ate, jb, dxb, dzb, rr2b, wb, gxi, gzi, gxj, &
                          gzj, acc, visc_dt)
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), pr(*), rt(*), m(*), cs(*)
        real(wp), intent(inout) :: ax(*), az(*), ar(*), ux(*), wx(*), ate(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: dxb(*), dzb(*), rr2b(*), wb(*)
        real(wp), intent(in) :: gxi(*), gzi(*), gxj(*), gzj(*)
        real(wp), intent(inout) :: acc(6), visc_dt
        integer(ip) :: k, j
        real(wp) :: ui, wi, rhoi, pri, mi, csi, rti
        real(wp) :: axi, azi, ari, uxi, wxi, atei, vdt
        real(wp) :: dux, duz, dot, rhobar_inv, visc, coef, dfu, dfu_j, &
                    inv_r2, eta2, ah, inv_wdp
        logical :: tensile
        ui = u(s); wi = w(s); rhoi = rho(s)
        pri = pr(s); mi = m(s); csi = cs(s)
        eta2 = fp%eta2
        ah = -fp%alpha * 0.5_wp * fp%kernel%h
        ! a loop-invariant test: gcc makes one loop for each kind of kernel
        tensile = fp%kernel%tensile
        rti = 0
        if (tensile) rti = rt(s)
        inv_wdp = fp%kernel%one_over_wdp
        axi = 0; azi = 0; ari = 0; uxi = 0; wxi = 0; atei = 0
        vdt = visc_dt
        do k = 1, nbat
            j = jb(k)
            call pair_motion(ui, wi, u(j), w(j), rhoi, rho(j), dxb(k), &
                             dzb(k), rr2b(k), eta2, dux, duz, dot, inv_r2, &
                             rhobar_inv, vdt)
            visc = artificial_viscosity(ah, csi, cs(j), dot, inv_r2, &
                                        rhobar_inv)
            coef = pri + pr(j)
            if (tensile) coef = coef + tensile_pair(rti, rt(j), wb(k), inv_wdp)
            coef = coef + visc
            axi = axi - m(j) * coef * gxi(k)
            azi = azi - m(j) * coef * gzi(k)
            ax(j) = ax(j) + mi * coef * gxj(k)
            az(j) = az(j) + mi * coef * gzj(k)
            dfu = continuity_pair(gxi(k), gzi(k), dux, duz)
            dfu_j = continuity_pair(gxj(k), gzj(k), dux, duz)
            ari = ari + m(j) * dfu
            ar(j) = ar(j) + mi * dfu_j
            atei = atei + m(j) * 0.5_wp * coef * dfu
            ate(j) = ate(j) + mi * 0.5_wp * coef * dfu_j
            call xsph_pair(dux, duz, mi, m(j), wb(k), rhobar_inv, &
                           uxi, wxi, ux(j), wx(j))
        end do
        acc = [axi, azi, ari, uxi, wxi, atei]
        visc_dt = vdt
    end subroutine water_loop

    !> delta-SPH density diffusion with its hydrostatic correction
    !> (`diffusion_pair`) for the water kinds of scene, whose own loops
    !> leave it out: fluid-fluid pairs only.  Adds particle s's share to
    !> ari, the neighbours' to ar.
    subroutine water_diffusion_loop(fp, s, nbat, rho, m, fl, ar, jb, dzb, &
                                    rr2b, fb, ari)
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: rho(*), m(*), fl(*)
        real(wp), intent(inout) :: ar(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: dzb(*), rr2b(*), fb(*)
        real(wp), intent(inout) :: ari
        integer(ip) :: k, j, gexp
        real(wp) :: dhc, grc2, rho0, vi, cont, sumi
        if (fl(s) < 0.5_wp) return
        dhc = fp%delta_hc * fp%c0
        grc2 = fp%gravity * fp%rho0 / fp%c0**2
        rho0 = fp%rho0
        gexp = nint(fp%gamma) - 2
        vi = m(s) / rho(s)
        sumi = 0
        do k = 1, nbat
            j = jb(k)
            cont = diffusion_pair(dhc, fl(j), rho(s), rho(j), dzb(k), grc2, &
                                  2 * rho0 / (rho(s) + rho(j)), gexp, fb(k), &
                                  rr2b(k), 1 / (rr2b(k) + fp%eta2))
            sumi = sumi + cont * m(j) / rho(j)
            ar(j) = ar(j) - cont * vi
        end do
        ari = ari + sumi
    end subroutine water_diffusion_loop

    !> The tensile terms of the batch into tb (zero for kernels without
    !> the correction), to be added to the pressure term.
    subroutine tensile_loop(fp, s, nbat, pr, p, jb, wb, tb)
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: pr(*), p(*), wb(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(out) :: tb(*)
        integer(ip) :: k, j
        real(wp) :: ra, inv_wdp
        if (.not. fp%kernel%tensile) then
            tb(1:nbat) = 0
            return
        end if
        ra = tensile_coefficient(pr(s), p(s))
        inv_wdp = fp%kernel%one_over_wdp
        !$omp simd private(j)
        do k = 1, nbat
            j = jb(k)
            tb(k) = tensile_pair(ra, tensile_coefficient(pr(j), p(j)), wb(k), &
                                 inv_wdp)
        end do
    end subroutine tensile_loop

    !> Each particle's tensile coefficient R (`water_loop`, `laminar_loop`,
    !> `sps_loop`), 0 for kernels without the correction.
    subroutine tensile_coefficients(tensile, n, pr, p, rt)
        logical, intent(in) :: tensile
        integer(ip), intent(in) :: n
        real(wp), intent(in) :: pr(*), p(*)
        real(wp), intent(out) :: rt(*)
        integer(ip) :: s
        if (.not. tensile) then
            rt(1:n) = 0
            return
        end if
        do s = 1, n
            rt(s) = tensile_coefficient(pr(s), p(s))
        end do
    end subroutine tensile_coefficients

    !> `water_loop` with the laminar viscosity in place of the artificial
    !> one: the terms of each side added together before they go to the
    !> neighbour.  rt: each particle's tensile coefficient.
    subroutine laminar_loop(fp, s, nbat, u, w, rho, pr, rt, m, ax, az, ar, &
                            ux, wx, ate, jb, dxb, dzb, rr2b, wb, gxi, gzi, &
                            gxj, gzj, acc, visc_dt)
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), pr(*), rt(*), m(*)
        real(wp), intent(inout) :: ax(*), az(*), ar(*), ux(*), wx(*), ate(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: dxb(*), dzb(*), rr2b(*), wb(*)
        real(wp), intent(in) :: gxi(*), gzi(*), gxj(*), gzj(*)
        real(wp), intent(inout) :: acc(6), visc_dt
        integer(ip) :: k, j
        real(wp) :: ui, wi, rhoi, pri, mi, rti, axi, azi, ari, uxi, wxi, &
                    atei, vdt, dux, duz, dot, inv_r2, rhobar_inv, coef, &
                    dfu, dfu_j, lam, lam_j, q, inv_wdp, two_nu
        ui = u(s); wi = w(s); rhoi = rho(s); pri = pr(s); mi = m(s)
        rti = rt(s)
        inv_wdp = fp%kernel%one_over_wdp
        two_nu = 2 * fp%nu
        axi = 0; azi = 0; ari = 0; uxi = 0; wxi = 0; atei = 0
        vdt = visc_dt
        do k = 1, nbat
            j = jb(k)
            call pair_motion(ui, wi, u(j), w(j), rhoi, rho(j), dxb(k), &
                             dzb(k), rr2b(k), fp%eta2, dux, duz, dot, &
                             inv_r2, rhobar_inv, vdt)
            coef = pressure_pair(pri, pr(j), &
                                 tensile_pair(rti, rt(j), wb(k), inv_wdp))
            dfu = continuity_pair(gxi(k), gzi(k), dux, duz)
            dfu_j = continuity_pair(gxj(k), gzj(k), dux, duz)
            call laminar_pair(two_nu, rhobar_inv, inv_r2, dxb(k), dzb(k), &
                              gxi(k), gzi(k), gxj(k), gzj(k), dux, duz, lam, &
                              lam_j, q)
            axi = axi + m(j) * (lam * dux - coef * gxi(k))
            azi = azi + m(j) * (lam * duz - coef * gzi(k))
            ax(j) = ax(j) + mi * (coef * gxj(k) - lam_j * dux)
            az(j) = az(j) + mi * (coef * gzj(k) - lam_j * duz)
            ari = ari + m(j) * dfu
            ar(j) = ar(j) + mi * dfu_j
            atei = atei + m(j) * (0.5_wp * coef * dfu + lam * q)
            ate(j) = ate(j) + mi * (0.5_wp * coef * dfu_j + lam_j * q)
            call xsph_pair(dux, duz, mi, m(j), wb(k), rhobar_inv, &
                           uxi, wxi, ux(j), wx(j))
        end do
        acc = [axi, azi, ari, uxi, wxi, atei]
        visc_dt = vdt
    end subroutine laminar_loop

    !> `laminar_loop` with the SPS stress and the velocity gradients in the
    !> same loop (10 scattered updates per pair instead of 16).  txx, txz,
    !> tzz: each particle's tau / rho^2.
    subroutine sps_loop(fp, s, nbat, u, w, rho, pr, rt, m, fl, txx, txz, &
                        tzz, ax, az, ar, ux, wx, ate, gxx, gxz, gzx, gzz, jb, &
                        dxb, dzb, rr2b, wb, gxi, gzi, gxj, gzj, acc, visc_dt)
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), pr(*), rt(*), m(*), fl(*)
        real(wp), intent(in) :: txx(*), txz(*), tzz(*)
        real(wp), intent(inout) :: ax(*), az(*), ar(*), ux(*), wx(*), ate(*)
        real(wp), intent(inout) :: gxx(*), gxz(*), gzx(*), gzz(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: dxb(*), dzb(*), rr2b(*), wb(*)
        real(wp), intent(in) :: gxi(*), gzi(*), gxj(*), gzj(*)
        real(wp), intent(inout) :: acc(6), visc_dt
        integer(ip) :: k, j
        real(wp) :: ui, wi, rhoi, pri, mi, rti, vi, axi, azi, ari, uxi, wxi, &
                    atei, vdt, sxx, sxz, szx, szz, dux, duz, dot, inv_r2, &
                    rhobar_inv, coef, dfu, dfu_j, lam, lam_j, q, fx, fz, &
                    fxj, fzj, vj, f, fux, fuz, inv_wdp, two_nu, wf1
        ui = u(s); wi = w(s); rhoi = rho(s); pri = pr(s); mi = m(s)
        rti = rt(s)
        inv_wdp = fp%kernel%one_over_wdp
        two_nu = 2 * fp%nu
        wf1 = fp%wall_factor - 1
        axi = 0; azi = 0; ari = 0; uxi = 0; wxi = 0; atei = 0
        vdt = visc_dt
        vi = mi / rhoi
        sxx = 0; sxz = 0; szx = 0; szz = 0
        do k = 1, nbat
            j = jb(k)
            call pair_motion(ui, wi, u(j), w(j), rhoi, rho(j), dxb(k), &
                             dzb(k), rr2b(k), fp%eta2, dux, duz, dot, &
                             inv_r2, rhobar_inv, vdt)
            coef = pressure_pair(pri, pr(j), &
                                 tensile_pair(rti, rt(j), wb(k), inv_wdp))
            dfu = continuity_pair(gxi(k), gzi(k), dux, duz)
            dfu_j = continuity_pair(gxj(k), gzj(k), dux, duz)
            call laminar_pair(two_nu, rhobar_inv, inv_r2, dxb(k), dzb(k), &
                              gxi(k), gzi(k), gxj(k), gzj(k), dux, duz, lam, &
                              lam_j, q)
            call sps_pair(txx(s), txz(s), tzz(s), txx(j), txz(j), tzz(j), &
                          gxi(k), gzi(k), gxj(k), gzj(k), fx, fz, fxj, fzj)
            axi = axi + m(j) * (lam * dux - coef * gxi(k) + fx)
            azi = azi + m(j) * (lam * duz - coef * gzi(k) + fz)
            ax(j) = ax(j) + mi * (coef * gxj(k) - lam_j * dux - fxj)
            az(j) = az(j) + mi * (coef * gzj(k) - lam_j * duz - fzj)
            ari = ari + m(j) * dfu
            ar(j) = ar(j) + mi * dfu_j
            atei = atei + m(j) * (0.5_wp * (coef * dfu - dux * fx &
                                            - duz * fz) + lam * q)
            ate(j) = ate(j) + mi * (0.5_wp * (coef * dfu_j - dux * fxj &
                                              - duz * fzj) + lam_j * q)
            call xsph_pair(dux, duz, mi, m(j), wb(k), rhobar_inv, &
                           uxi, wxi, ux(j), wx(j))
            vj = m(j) / rho(j)
            f = wall_mirror(wf1, fl(s), fl(j))
            fux = f * dux
            fuz = f * duz
            call gradient_pair(fux, fuz, vi, vj, gxi(k), gzi(k), gxj(k), &
                               gzj(k), sxx, sxz, szx, szz, gxx(j), gxz(j), &
                               gzx(j), gzz(j))
        end do
        gxx(s) = gxx(s) + sxx
        gxz(s) = gxz(s) + sxz
        gzx(s) = gzx(s) + szx
        gzz(s) = gzz(s) + szz
        acc = [axi, azi, ari, uxi, wxi, atei]
        visc_dt = vdt
    end subroutine sps_loop

    !> All the pair terms of a multi-phase scene (model.md 3), in one loop
    !> (as four loops, with about fifteen divisions per pair, the movable
    !> bed took 30 % longer; see README):
    !> - continuity in Grenier's form rho_i sum_j V_j v_ij.grad W (eq. 8),
    !>   which stays right across a density jump, with the delta-SPH
    !>   density diffusion between fluid particles of one phase, with that
    !>   phase's constants (the density jump at an interface is real);
    !> - the multi-fluid pressure term with Grenier's R_ij
    !>   (`multiphase_pressure`) in place of the P_i/rho_i^2 + P_j/rho_j^2
    !>   the paper prints in eq. 9: with the printed form the sand-water
    !>   interface (density ratio 1.9) of the coarse movable-bed case blows
    !>   up at t = 0.12 s (README "Two-phase model"); the tensile term tb;
    !> - viscosity with the dynamic viscosity eta of each particle (rho nu
    !>   for water, mu(I) for sediment): the harmonic mean within a phase
    !>   (for water it is exactly the laminar term), Owen's mixture
    !>   viscosity between water and sediment (or the harmonic mean when
    !>   Owen is off);
    !> - the thermal energy, XSPH and the velocity gradients (for the
    !>   strain rate);
    !> - the sums of the solid concentration C_i = sum_j delta_j W_ij /
    !>   sum_j W_ij over fluid neighbours (eq. 19), for the next evaluation.
    !> irho: each particle's 1 / rho; ph its phase, rref its phase's rho0,
    !> sed 1 for sediment, nuw the water's nu (0 for sediment).
    subroutine two_phase_loop(fp, s, nbat, u, w, rho, irho, p, m, fl, ph, &
                              rref, sed, nuw, eta, conc, ax, az, ar, ux, wx, &
                              ate, cw, cd, gxx, gxz, gzx, gzz, jb, dxb, dzb, &
                              rr2b, wb, fb, tb, acc, visc_dt)
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), irho(*), p(*), m(*), &
                                fl(*), ph(*), rref(*), sed(*), nuw(*), &
                                eta(*), conc(*)
        real(wp), intent(inout) :: ax(*), az(*), ar(*), ux(*), wx(*), &
                                   ate(*), cw(*), cd(*), gxx(*), gxz(*), &
                                   gzx(*), gzz(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: dxb(*), dzb(*), rr2b(*), wb(*), fb(*)
        !> in: the tensile terms (zero without the correction); out: the
        !> implicit step's share of each pair's viscous factor (lam: m_j
        !> lam v_ij is the pair's viscous acceleration): lam for a pair that
        !> touches the sediment when the step is implicit, else 0
        real(wp), intent(inout) :: tb(*)
        real(wp), intent(inout) :: acc(6), visc_dt
        integer(ip) :: k, j, kp, gexp
        real(wp) :: axi, azi, ari, uxi, wxi, atei, cwi, cdi, sxx, sxz, szx, &
                    szz, vdt, dux, duz, gx, gz, dot, dfu, inv_r2, rhobar_inv, &
                    vi, vj, diff, pres, ei, ej, harm, wallf, visc_geom, &
                    lam_h, lam_o, lam, e, cont, dug, dwg
        real(wp) :: kk, eta2, ows, vexp, dhc, grc2, rho0d, wf1
        kk = fp%interface_k
        eta2 = fp%eta2
        wf1 = fp%wall_factor - 1
        ows = merge(1.0_wp, 0.0_wp, fp%owen)
        ! 0: the viscous term of the sediment's pairs is left to
        ! `implicit_viscous_step`
        vexp = merge(0.0_wp, 1.0_wp, fp%viscous_implicit)
        ! density diffusion: the constants of particle s's phase (a pair
        ! takes part only within one phase); none for a boundary particle
        dhc = 0; grc2 = 0; rho0d = 1; gexp = 0
        if (fp%delta_hc > 0 .and. fl(s) > 0.5_wp) then
            kp = nint(ph(s))
            dhc = fp%ph_dhc(kp); grc2 = fp%ph_grc2(kp)
            rho0d = fp%ph_rho0(kp); gexp = fp%ph_gexp(kp)
        end if
        vi = m(s) * irho(s)
        axi = 0; azi = 0; ari = 0; uxi = 0; wxi = 0; atei = 0
        cwi = 0; cdi = 0; sxx = 0; sxz = 0; szx = 0; szz = 0
        vdt = visc_dt
        do k = 1, nbat
            j = jb(k)
            call pair_motion(u(s), w(s), u(j), w(j), rho(s), rho(j), dxb(k), &
                             dzb(k), rr2b(k), eta2, dux, duz, dot, inv_r2, &
                             rhobar_inv, vdt)
            gx = fb(k) * dxb(k)
            gz = fb(k) * dzb(k)
            vj = m(j) * irho(j)
            dfu = continuity_pair(gx, gz, dux, duz)
            ! 1 for two fluid particles of different phases
            diff = fl(s) * fl(j) * merge(1.0_wp, 0.0_wp, ph(s) /= ph(j))
            ! a boundary side takes the viscosity of the fluid side, and
            ! (no-slip walls) mirrors the fluid velocity
            wallf = wall_mirror(wf1, fl(s), fl(j))
            ei = fl(s) * eta(s) + (1 - fl(s)) * eta(j)
            ej = fl(j) * eta(j) + (1 - fl(j)) * eta(s)
            harm = harmonic_viscosity(ei, ej)
            visc_geom = fb(k) * rr2b(k) * inv_r2 * wallf
            lam_h = 2 * harm * irho(s) * irho(j) * visc_geom
            ! the interface terms (R_ij, Owen's viscosity) only where the
            ! phases meet, a few pairs in a hundred: elsewhere they are
            ! exactly zero (diff 0), and their two divisions are skipped
            if (diff > 0) then
                pres = multiphase_pressure(p(s), p(j), diff, kk, rref(s), &
                                           rref(j), irho(s), irho(j)) + tb(k)
                lam_o = owen_viscosity(sed(s), sed(j), rref(s), rref(j), &
                                       nuw(s), nuw(j), conc(s), conc(j), &
                                       rhobar_inv, visc_geom)
                lam = ows * lam_o + (1 - ows) * lam_h
            else
                pres = (p(s) + p(j)) * irho(s) * irho(j) + tb(k)
                lam = lam_h
            end if
            ! with the implicit step, only the pairs that touch the
            ! sediment go to it; the others (water-water, water-wall:
            ! sigma ~ 1e-6) stay explicit here
            tb(k) = (1 - vexp) * min(1.0_wp, sed(s) + sed(j)) * lam
            lam = lam - tb(k)
            ! momentum: pressure and explicit viscosity
            axi = axi - m(j) * (pres * gx - lam * dux)
            azi = azi - m(j) * (pres * gz - lam * duz)
            ax(j) = ax(j) + m(s) * (pres * gx - lam * dux)
            az(j) = az(j) + m(s) * (pres * gz - lam * duz)
            e = 0.5_wp * (pres * dfu - lam * (dux * dux + duz * duz))
            atei = atei + m(j) * e
            ate(j) = ate(j) + m(s) * e
            cont = diffusion_pair(dhc, fl(s) * fl(j) * (1 - merge(1.0_wp, &
                                  0.0_wp, ph(s) /= ph(j))), rho(s), rho(j), &
                                  dzb(k), grc2, rho0d * rhobar_inv, gexp, &
                                  fb(k), rr2b(k), inv_r2)
            ari = ari + vj * (rho(s) * dfu + cont)
            ar(j) = ar(j) + vi * (rho(j) * dfu - cont)
            call xsph_pair(dux, duz, m(s), m(j), wb(k), rhobar_inv, &
                           uxi, wxi, ux(j), wx(j))
            dug = wallf * dux
            dwg = wallf * duz
            call gradient_pair(dug, dwg, vi, vj, gx, gz, gx, gz, sxx, sxz, &
                               szx, szz, gxx(j), gxz(j), gzx(j), gzz(j))
            ! solid concentration sums
            cwi = cwi + fl(j) * wb(k)
            cdi = cdi + fl(j) * sed(j) * wb(k)
            cw(j) = cw(j) + fl(s) * wb(k)
            cd(j) = cd(j) + fl(s) * sed(s) * wb(k)
        end do
        acc = acc + [axi, azi, ari, uxi, wxi, atei]
        cw(s) = cw(s) + cwi
        cd(s) = cd(s) + cdi
        gxx(s) = gxx(s) + sxx
        gxz(s) = gxz(s) + sxz
        gzx(s) = gzx(s) + szx
        gzz(s) = gzz(s) + szz
        visc_dt = vdt
    end subroutine two_phase_loop

    !> The pair terms of a single-phase mu(I) scene, in one loop (as four
    !> loops the collapse took 13 % longer, README): pressure with the
    !> tensile term tb, continuity with the density diffusion between
    !> fluid particles, thermal energy, XSPH (no artificial viscosity), the
    !> velocity gradients and the transpose part of the stress:
    !>
    !> div(eta grad v^T), the part of the granular stress divergence
    !> div(eta (grad v + grad v^T)) that the laminar term div(eta grad v)
    !> leaves out, component a: d_b (eta d_a v_b), as sum_j m_j (B_i /
    !> rho_i^2 + B_j / rho_j^2)_ab d_b W_ij with B_ab = eta d_a v_b of each
    !> particle (held as B / rho^2: bxx, bxz, bzx, bzz) from the last
    !> evaluation (zero for granular_form 1).  With a uniform viscosity and
    !> a divergence-free flow it vanishes; with the viscosity of mu(I),
    !> which follows the pressure and the strain rate, it does not: without
    !> it a spreading (extensional) flow feels half of its stress.  Against
    !> a boundary particle the granular side's B acts on both sides (the
    !> stress continues into the wall).  The laminar term keeps the
    !> particle-scale (zig-zag) velocity modes damped, which a divergence
    !> of SPH gradients alone does not see.
    !>
    !> The viscous term itself is `granular_pair_coefficients` (implicit)
    !> or `granular_viscous_loop`.
    subroutine granular_loop(fp, s, nbat, u, w, rho, pr, m, fl, bxx, bxz, &
                             bzx, bzz, ax, az, ar, ux, wx, ate, gxx, gxz, gzx, &
                             gzz, jb, dxb, dzb, rr2b, wb, fb, tb, acc, visc_dt)
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), pr(*), m(*), fl(*), &
                                bxx(*), bxz(*), bzx(*), bzz(*)
        real(wp), intent(inout) :: ax(*), az(*), ar(*), ux(*), wx(*), &
                                   ate(*), gxx(*), gxz(*), gzx(*), gzz(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: dxb(*), dzb(*), rr2b(*), wb(*), fb(*), tb(*)
        real(wp), intent(inout) :: acc(6), visc_dt
        integer(ip) :: k, j, gexp
        real(wp) :: axi, azi, ari, uxi, wxi, atei, sxx, sxz, szx, szz, vdt, &
                    dux, duz, gx, gz, dot, inv_r2, rhobar_inv, coef, dfu, &
                    ws, wj, tx, tz, cont, vi, vj, wallf, dug, dwg, ftx, ftz
        real(wp) :: eta2, dhc, grc2, rho0, wf1
        eta2 = fp%eta2
        wf1 = fp%wall_factor - 1
        dhc = 0; grc2 = 0; rho0 = fp%rho0; gexp = nint(fp%gamma) - 2
        if (fp%delta_hc > 0) then
            dhc = fp%delta_hc * fp%c0
            grc2 = fp%gravity * fp%rho0 / fp%c0**2
        end if
        vi = m(s) / rho(s)
        axi = 0; azi = 0; ari = 0; uxi = 0; wxi = 0; atei = 0
        sxx = 0; sxz = 0; szx = 0; szz = 0
        vdt = visc_dt
        do k = 1, nbat
            j = jb(k)
            call pair_motion(u(s), w(s), u(j), w(j), rho(s), rho(j), dxb(k), &
                             dzb(k), rr2b(k), eta2, dux, duz, dot, inv_r2, &
                             rhobar_inv, vdt)
            gx = fb(k) * dxb(k)
            gz = fb(k) * dzb(k)
            vj = m(j) / rho(j)
            coef = pressure_pair(pr(s), pr(j), tb(k))
            dfu = continuity_pair(gx, gz, dux, duz)
            ! the transpose stress: weights of the two sides 1 and 1
            ! between granular particles, 2 and 0 against a boundary one
            ws = fl(s) * (2 - fl(j))
            wj = fl(j) * (2 - fl(s))
            call transpose_stress(ws, wj, bxx(s), bxz(s), bzx(s), bzz(s), &
                                  bxx(j), bxz(j), bzx(j), bzz(j), gx, gz, &
                                  tx, tz)
            ftx = coef * gx - tx
            ftz = coef * gz - tz
            axi = axi - m(j) * ftx
            azi = azi - m(j) * ftz
            ax(j) = ax(j) + m(s) * ftx
            az(j) = az(j) + m(s) * ftz
            atei = atei + m(j) * 0.5_wp * (coef * dfu - dux * tx - duz * tz)
            ate(j) = ate(j) + m(s) * 0.5_wp * (coef * dfu - dux * tx - duz * tz)
            cont = diffusion_pair(dhc, fl(s) * fl(j), rho(s), rho(j), dzb(k), &
                                  grc2, 2 * rho0 / (rho(s) + rho(j)), gexp, &
                                  fb(k), rr2b(k), inv_r2)
            ari = ari + m(j) * dfu + cont * vj
            ar(j) = ar(j) + m(s) * dfu - cont * vi
            call xsph_pair(dux, duz, m(s), m(j), wb(k), rhobar_inv, &
                           uxi, wxi, ux(j), wx(j))
            wallf = wall_mirror(wf1, fl(s), fl(j))
            dug = wallf * dux
            dwg = wallf * duz
            call gradient_pair(dug, dwg, vi, vj, gx, gz, gx, gz, sxx, sxz, &
                               szx, szz, gxx(j), gxz(j), gzx(j), gzz(j))
        end do
        acc = acc + [axi, azi, ari, uxi, wxi, atei]
        gxx(s) = gxx(s) + sxx
        gxz(s) = gxz(s) + sxz
        gzx(s) = gzx(s) + szx
        gzz(s) = gzz(s) + szz
        visc_dt = vdt
    end subroutine granular_loop

    !> The viscous term of a mu(I) granular fluid (explicit): the laminar
    !> term with the pair viscosity eta_ij, the harmonic mean, in place of
    !> rho nu: sum_j m_j 2 eta_ij / (rho_i rho_j) r.grad W / (r^2 + eta^2)
    !> v_ij.  Against a boundary particle the viscosity is
    !> `wall_viscosity` (a wall as rough as the material, at the wall's
    !> normal stress).
    subroutine granular_viscous_loop(s, nbat, fp, u, w, rho, m, fl, eta, p, &
                                     gam, ax, az, ate, jb, rr2b, fb, acc)
        integer(ip), intent(in) :: s, nbat
        type(force_params_t), intent(in) :: fp
        real(wp), intent(in) :: u(*), w(*), rho(*), m(*), fl(*), eta(*), &
                                p(*), gam(*)
        real(wp), intent(inout) :: ax(*), az(*), ate(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: rr2b(*), fb(*)
        real(wp), intent(inout) :: acc(6)
        integer(ip) :: k, j
        real(wp) :: axi, azi, atei, lam, dux, duz, eij, f, both
        axi = 0; azi = 0; atei = 0
        ! pass 1: the pairs of two granular particles, with the
        ! harmonic mean; pass 2: the few wall pairs, with `wall_viscosity`
        do k = 1, nbat
            j = jb(k)
            both = fl(s) * fl(j)
            eij = both * harmonic_viscosity(eta(s), eta(j))
            dux = u(s) - u(j)
            duz = w(s) - w(j)
            lam = granular_viscous_pair(eij, rho(s), rho(j), fb(k), rr2b(k), &
                                        fp%eta2)
            call viscous_exchange(m(s), m(j), lam, dux, duz, axi, azi, atei, &
                                  ax(j), az(j), ate(j))
        end do
        do k = 1, nbat
            j = jb(k)
            if (fl(s) * fl(j) > 0.5_wp) cycle
            eij = wall_viscosity(fp, s, j, fl, p, gam)
            ! no-slip walls: the wall side mirrors the fluid velocity
            f = fp%wall_factor
            dux = f * (u(s) - u(j))
            duz = f * (w(s) - w(j))
            lam = granular_viscous_pair(eij, rho(s), rho(j), fb(k), rr2b(k), &
                                        fp%eta2)
            call viscous_exchange(m(s), m(j), lam, dux, duz, axi, azi, atei, &
                                  ax(j), az(j), ate(j))
        end do
        acc(1) = acc(1) + axi
        acc(2) = acc(2) + azi
        acc(6) = acc(6) + atei
    end subroutine granular_viscous_loop

    !> The pair factor lam of a viscous term with the pair's dynamic
    !> viscosity eij: 2 eij / (rho_i rho_j) r.grad W / (r^2 + eta^2) (m_j
    !> lam v_ij is i's acceleration).
    elemental real(wp) function granular_viscous_pair(eij, rhoi, rhoj, fb, &
                                                      rr2, eta2) result(lam)
        real(wp), intent(in) :: eij, rhoi, rhoj, fb, rr2, eta2
        lam = 2 * eij / (rhoi * rhoj) * fb * rr2 / (rr2 + eta2)
    end function granular_viscous_pair

    !> A viscous pair factor's momentum and thermal energy, to both sides.
    elemental subroutine viscous_exchange(mi, mj, lam, dux, duz, axi, azi, &
                                          atei, axj, azj, atej)
        real(wp), intent(in) :: mi, mj, lam, dux, duz
        real(wp), intent(inout) :: axi, azi, atei, axj, azj, atej
        real(wp) :: e
        e = -0.5_wp * lam * (dux * dux + duz * duz)
        axi = axi + mj * lam * dux
        azi = azi + mj * lam * duz
        axj = axj - mi * lam * dux
        azj = azj - mi * lam * duz
        atei = atei + mj * e
        atej = atej + mi * e
    end subroutine viscous_exchange

    !> Viscosity of a granular-wall pair: mu(I) of the granular particle's
    !> strain rate and pressure, that pressure taken at least half the
    !> wall particle's (both clipped at zero).  A wall particle carries
    !> the weight of what lies on it; a single layer of grains on it has
    !> half that weight per area at its centre, but the SPH pressure of a
    !> thin layer under a free surface falls to zero, and with it the
    !> friction: the foot of a collapse then slid on the floor for ever.
    !> Under a thick layer the granular particle's own pressure is the
    !> larger and acts alone, as in the harmonic-mean term.
    pure real(wp) function wall_viscosity(fp, s, j, fl, p, gam) result(eta_w)
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, j
        real(wp), intent(in) :: fl(*), p(*), gam(*)
        integer(ip) :: a, b
        a = merge(s, j, fl(s) > 0.5_wp)   ! the granular side
        b = merge(j, s, fl(s) > 0.5_wp)   ! the wall side
        eta_w = granular_viscosity(fp%material, gam(a), &
                                   max(p(a), 0.5_wp * p(b), 0.0_wp))
    end function wall_viscosity

    !> The implicit form of `granular_viscous_loop`: for each pair of the
    !> batch the coefficient kappa = -m_i m_j 2 eta_ij / (rho_i rho_j)
    !> r.grad W / (r^2 + eta^2) f >= 0 (f the no-slip factor of wall
    !> pairs): a vectorised pass with the harmonic mean, then the few wall
    !> pairs again with `wall_viscosity`.
    subroutine granular_pair_coefficients(fp, s, nbat, jb, fl, eta, m, rho, &
                                          p, gam, fb, rr2b, vpi, vpj, vpk)
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat, jb(*)
        real(wp), intent(in) :: fl(*), eta(*), m(*), rho(*), p(*), gam(*), &
                                fb(*), rr2b(*)
        integer(ip), intent(out) :: vpi(*), vpj(*)
        real(wp), intent(out) :: vpk(*)
        integer(ip) :: k, j
        real(wp) :: ej, g
        !$omp simd private(j, ej, g)
        do k = 1, nbat
            j = jb(k)
            ej = eta(j) + tiny(1.0_wp)
            ! -m_i m_j 2 eta_ij / (rho_i rho_j) F r^2 / (r^2 + eta^2), with
            ! eta_ij = 2 eta_i eta_j / (eta_i + eta_j), one division
            g = -4 * m(s) * m(j) * eta(s) * ej * fb(k) * rr2b(k) &
                / ((eta(s) + ej) * rho(s) * rho(j) * (rr2b(k) + fp%eta2))
            vpi(k) = s
            vpj(k) = j
            vpk(k) = g
        end do
        do k = 1, nbat
            j = jb(k)
            if (fl(s) * fl(j) > 0.5_wp) cycle
            ! no-slip walls: the wall side mirrors the fluid velocity
            vpk(k) = -m(s) * m(j) * 2 * wall_viscosity(fp, s, j, fl, p, gam) &
                     / (rho(s) * rho(j)) * fb(k) * rr2b(k) &
                     / (rr2b(k) + fp%eta2) * fp%wall_factor
        end do
    end subroutine granular_pair_coefficients

    !> The SPS stress term alone (scenes whose other terms are a Riemann
    !> solver's), with tau / rho^2 as SPHysics holds it (of the previous
    !> evaluation, see `time_schemes`).
    subroutine sps_stress_loop(s, nbat, u, w, m, txx, txz, tzz, ax, az, ate, &
                               jb, gxi, gzi, gxj, gzj, acc)
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), m(*), txx(*), txz(*), tzz(*)
        real(wp), intent(inout) :: ax(*), az(*), ate(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: gxi(*), gzi(*), gxj(*), gzj(*)
        real(wp), intent(inout) :: acc(6)
        integer(ip) :: k, j
        real(wp) :: axi, azi, atei, fx, fz, fxj, fzj, dux, duz
        axi = 0; azi = 0; atei = 0
        do k = 1, nbat
            j = jb(k)
            call sps_pair(txx(s), txz(s), tzz(s), txx(j), txz(j), tzz(j), &
                          gxi(k), gzi(k), gxj(k), gzj(k), fx, fz, fxj, fzj)
            dux = u(s) - u(j)
            duz = w(s) - w(j)
            axi = axi + m(j) * fx
            azi = azi + m(j) * fz
            ax(j) = ax(j) - m(s) * fxj
            az(j) = az(j) - m(s) * fzj
            atei = atei - m(j) * 0.5_wp * (dux * fx + duz * fz)
            ate(j) = ate(j) - m(s) * 0.5_wp * (dux * fxj + duz * fzj)
        end do
        acc(1) = acc(1) + axi
        acc(2) = acc(2) + azi
        acc(6) = acc(6) + atei
    end subroutine sps_stress_loop

    !> Vorticity of fluid particles, SPHysics' curl: the y component
    !> omega_y = du/dz - dw/dx (y into the page), by
    !> sum_j (m_j / rho_i) ((w_i - w_j) dW/dx - (u_i - u_j) dW/dz) over fluid
    !> neighbours (note m_j / rho_i, as the original).
    subroutine vorticity_loop(s, nbat, u, w, rho, m, fl, vt, jb, gxi, gzi, &
                              gxj, gzj)
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: u(*), w(*), rho(*), m(*), fl(*)
        real(wp), intent(inout) :: vt(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: gxi(*), gzi(*), gxj(*), gzj(*)
        integer(ip) :: k, j
        real(wp) :: vi, c, cj, both
        vi = 0
        do k = 1, nbat
            j = jb(k)
            both = fl(s) * fl(j)
            c = both * ((w(s) - w(j)) * gxi(k) - (u(s) - u(j)) * gzi(k))
            cj = both * ((w(s) - w(j)) * gxj(k) - (u(s) - u(j)) * gzj(k))
            vi = vi + c * m(j) / rho(s)
            vt(j) = vt(j) + cj * m(s) / rho(j)
        end do
        vt(s) = vt(s) + vi
    end subroutine vorticity_loop

    !> The Shepard sums of SPHysics' kernel correction: sum_j V_j W_ij over
    !> fluid neighbours j, for both sides of each pair.
    subroutine kernel_sum_loop(s, nbat, rho, m, fl, sw, jb, wb)
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: rho(*), m(*), fl(*)
        real(wp), intent(inout) :: sw(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: wb(*)
        integer(ip) :: k, j
        real(wp) :: si
        si = 0
        do k = 1, nbat
            j = jb(k)
            si = si + fl(j) * wb(k) * m(j) / rho(j)
            sw(j) = sw(j) + fl(s) * wb(k) * m(s) / rho(s)
        end do
        sw(s) = sw(s) + si
    end subroutine kernel_sum_loop

    !> The velocity gradients alone (scenes whose other terms are a Riemann
    !> solver's), V_j = m_j / rho_j.
    subroutine gradient_loop(s, nbat, wall_factor, u, w, rho, m, fl, gxx, &
                             gxz, gzx, gzz, jb, gxi, gzi, gxj, gzj)
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: wall_factor
        real(wp), intent(in) :: u(*), w(*), rho(*), m(*), fl(*)
        real(wp), intent(inout) :: gxx(*), gxz(*), gzx(*), gzz(*)
        integer(ip), intent(in) :: jb(*)
        real(wp), intent(in) :: gxi(*), gzi(*), gxj(*), gzj(*)
        integer(ip) :: k, j
        real(wp) :: sxx, sxz, szx, szz, dux, duz, vi, vj, f, wf1
        sxx = 0; sxz = 0; szx = 0; szz = 0
        vi = m(s) / rho(s)
        wf1 = wall_factor - 1
        do k = 1, nbat
            j = jb(k)
            vj = m(j) / rho(j)
            f = wall_mirror(wf1, fl(s), fl(j))
            dux = f * (u(s) - u(j))
            duz = f * (w(s) - w(j))
            call gradient_pair(dux, duz, vi, vj, gxi(k), gzi(k), gxj(k), &
                               gzj(k), sxx, sxz, szx, szz, gxx(j), gxz(j), &
                               gzx(j), gzz(j))
        end do
        gxx(s) = gxx(s) + sxx
        gxz(s) = gxz(s) + sxz
        gzx(s) = gzx(s) + szx
        gzz(s) = gzz(s) + szz
    end subroutine gradient_loop

    include 'pair_terms.inc'
