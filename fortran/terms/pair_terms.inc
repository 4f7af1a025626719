!> The pair terms: each one pair's share of a physics term, written once.
!>
!> Included by the pair loops (`sweep/pair_loops.inc`, in module `sweep`),
!> so that gfortran inlines these elemental procedures into the loops'
!> bodies; from a module of their own they would be calls into another
!> object file, which do not inline.  A loop combines the terms of its scene kind and adds each
!> side's share to the sums.  (i, j): the pair; dx, dz = r_i - r_j; rr2 =
!> |r_ij|^2; (dux, duz) = v_i - v_j; (gxi, gzi) the kernel gradient as i
!> sees it, (gxj, gzj) as j does (the same unless corrected).

    !> The pair's relative motion: v_ij, v_ij.r_ij, 1 / (r^2 + eta^2), the
    !> inverse mean density 2 / (rho_i + rho_j), and the largest
    !> v_ij.r_ij / (r^2 + eta^2) so far (vdt, the viscous time step's).
    elemental subroutine pair_motion(ui, wi, uj, wj, rhoi, rhoj, dx, dz, &
                                     rr2, eta2, dux, duz, dot, inv_r2, &
                                     rhobar_inv, vdt)
        real(wp), intent(in) :: ui, wi, uj, wj, rhoi, rhoj, dx, dz, rr2, eta2
        real(wp), intent(out) :: dux, duz, dot, inv_r2, rhobar_inv
        real(wp), intent(inout) :: vdt
        dux = ui - uj
        duz = wi - wj
        dot = dx * dux + dz * duz
        inv_r2 = 1 / (rr2 + eta2)
        vdt = max(vdt, dot * inv_r2)
        rhobar_inv = 2 / (rhoi + rhoj)
    end subroutine pair_motion

    !> Continuity: v_ij.grad W as one side sees it (its share is m_j times
    !> this).
    elemental real(wp) function continuity_pair(gx, gz, dux, duz) result(d)
        real(wp), intent(in) :: gx, gz, dux, duz
        d = gx * dux + gz * duz
    end function continuity_pair

    !> The pressure term's factor P_i / rho_i^2 + P_j / rho_j^2 (pr: P /
    !> rho^2) plus the tensile term of the pair.
    elemental real(wp) function pressure_pair(pri, prj, tensile) result(c)
        real(wp), intent(in) :: pri, prj, tensile
        c = pri + prj + tensile
    end function pressure_pair

    !> A particle's tensile coefficient R (Monaghan 2000, SPHysics'
    !> factors): 0.01 P / rho^2 in compression, 0.2 |P| / rho^2 in tension.
    elemental real(wp) function tensile_coefficient(pr, p) result(r)
        real(wp), intent(in) :: pr, p
        r = merge(0.01_wp * pr, 0.2_wp * abs(pr), p > 0)
    end function tensile_coefficient

    !> The pair's tensile term (R_i + R_j) (W / W(dp))^4.
    elemental real(wp) function tensile_pair(ri, rj, w, inv_wdp) result(t)
        real(wp), intent(in) :: ri, rj, w, inv_wdp
        real(wp) :: fab
        fab = w * inv_wdp
        fab = fab * fab
        fab = fab * fab
        t = (ri + rj) * fab
    end function tensile_pair

    !> Monaghan's (1992) artificial viscosity Pi_ij, on approaching pairs;
    !> ah = -alpha h / 2.  (A merge of plain operands: a merge of
    !> expressions blocks SIMD.)
    elemental real(wp) function artificial_viscosity(ah, csi, csj, dot, &
                                                     inv_r2, rhobar_inv) &
        result(visc)
        real(wp), intent(in) :: ah, csi, csj, dot, inv_r2, rhobar_inv
        visc = ah * (csi + csj) * merge(dot, 0.0_wp, dot <= 0) * inv_r2 &
               * rhobar_inv
    end function artificial_viscosity

    !> Laminar viscosity (Lo & Shao 2002, model.md eq. 4): lam, lam_j =
    !> 4 nu / ((rho_i + rho_j)(r^2 + eta^2)) r.grad W as each side sees it
    !> (m_j lam v_ij is i's acceleration), and q = -|v_ij|^2 / 2, which
    !> times lam is the thermal energy rate.  two_nu: 2 nu.
    elemental subroutine laminar_pair(two_nu, rhobar_inv, inv_r2, dx, dz, &
                                      gxi, gzi, gxj, gzj, dux, duz, lam, &
                                      lam_j, q)
        real(wp), intent(in) :: two_nu, rhobar_inv, inv_r2, dx, dz, gxi, &
                                gzi, gxj, gzj, dux, duz
        real(wp), intent(out) :: lam, lam_j, q
        real(wp) :: lc
        lc = two_nu * rhobar_inv * inv_r2
        lam = lc * (dx * gxi + dz * gzi)
        lam_j = lc * (dx * gxj + dz * gzj)
        q = -0.5_wp * (dux * dux + duz * duz)
    end subroutine laminar_pair

    !> The SPS stress term (model.md eq. 5): (tau_i / rho_i^2 + tau_j /
    !> rho_j^2).grad W as i sees it (fx, fz) and as j does (fxj, fzj), from
    !> each side's tau / rho^2 (xx, xz, zz).
    elemental subroutine sps_pair(txxi, txzi, tzzi, txxj, txzj, tzzj, gxi, &
                                  gzi, gxj, gzj, fx, fz, fxj, fzj)
        real(wp), intent(in) :: txxi, txzi, tzzi, txxj, txzj, tzzj, gxi, &
                                gzi, gxj, gzj
        real(wp), intent(out) :: fx, fz, fxj, fzj
        real(wp) :: cxx, cxz, czz
        cxx = txxi + txxj
        cxz = txzi + txzj
        czz = tzzi + tzzj
        fx = cxx * gxi + cxz * gzi
        fz = cxz * gxi + czz * gzi
        fxj = cxx * gxj + cxz * gzj
        fzj = cxz * gxj + czz * gzj
    end subroutine sps_pair

    !> The factor of the velocity difference a no-slip wall sees: 1 between
    !> fluid particles, wall_factor (2: the wall mirrors the fluid
    !> velocity) in a fluid-wall pair; wf1 = wall_factor - 1, fl 1 for
    !> fluid, 0 for boundary.
    elemental real(wp) function wall_mirror(wf1, fli, flj) result(f)
        real(wp), intent(in) :: wf1, fli, flj
        f = 1 + wf1 * (1 - fli * flj)
    end function wall_mirror

    !> delta-SPH density diffusion (Molteni & Colagrossi 2009) without its
    !> hydrostatic part (Fourtakas et al. 2019): the pair's share c of d
    !> rho_i / dt = sum_j V_j c, c = 2 delta h c0 psi_ij r.grad W / (r^2 +
    !> eta^2), psi_ij = (rho_i - rho_j) - (z_j - z_i) g rho0 / c0^2 (rho0 /
    !> rho_ij)^(gamma - 2): the slope d rho / dz = -rho g / c^2 of the Tait
    !> equation at the pair's mean density.  It damps the acoustic noise of
    !> the pressure, which a mu(I) material feels directly (its strength is
    !> mu p); a material at rest in hydrostatic balance sees none of it.
    !> dhc: delta h c0; weight: 1 for a pair that takes part, else 0;
    !> grc2: g rho0 / c0^2; ratio: rho0 / rho_ij; gexp: gamma - 2, rounded
    !> (`int_power`); fb: the kernel's F (grad W = F r).
    elemental real(wp) function diffusion_pair(dhc, weight, rhoi, rhoj, dz, &
                                               grc2, ratio, gexp, fb, rr2, &
                                               inv_r2) result(c)
        real(wp), intent(in) :: dhc, weight, rhoi, rhoj, dz, grc2, ratio, &
                                fb, rr2, inv_r2
        integer(ip), intent(in) :: gexp
        real(wp) :: psi
        psi = (rhoi - rhoj) + dz * grc2 * int_power(ratio, gexp)
        c = 2 * dhc * weight * psi * fb * rr2 * inv_r2
    end function diffusion_pair

    !> x**n for |n| < 64 (config limits gamma), as libgcc's __powidf2
    !> computes it (the same product of squares, so the same value), but
    !> inlined and without branches: called per pair, the library's power
    !> kept the diffusion loop scalar (14 % of the collapse's sweep).  (The
    !> factor it gives is within 1 % of 1, and rounding the exponent moves
    !> it by less than 0.5 % of that.)
    elemental real(wp) function int_power(x, n) result(y)
        real(wp), intent(in) :: x
        integer(ip), intent(in) :: n
        real(wp) :: b
        integer(ip) :: a
        a = abs(n)
        b = x
        y = merge(b, 1.0_wp, btest(a, 0))
        b = b * b
        y = y * merge(b, 1.0_wp, btest(a, 1))
        b = b * b
        y = y * merge(b, 1.0_wp, btest(a, 2))
        b = b * b
        y = y * merge(b, 1.0_wp, btest(a, 3))
        b = b * b
        y = y * merge(b, 1.0_wp, btest(a, 4))
        b = b * b
        y = y * merge(b, 1.0_wp, btest(a, 5))
        if (n < 0) y = 1 / y
    end function int_power

    !> The pair viscosity of two particles of dynamic viscosities ei, ej:
    !> the harmonic mean 2 ei ej / (ei + ej) (model.md eq. 17).
    elemental real(wp) function harmonic_viscosity(ei, ej) result(eij)
        real(wp), intent(in) :: ei, ej
        eij = 2 * ei * ej / (ei + ej + tiny(1.0_wp))
    end function harmonic_viscosity

    !> The multi-fluid pressure term (P_i + P_j) / (rho_i rho_j) of Grenier
    !> et al. (2009) with the interface term R_ij = K |(rho_H - rho_L) /
    !> (rho_H + rho_L)| |P_i + P_j| / (rho_i rho_j) (eq. 10, a repulsion
    !> that keeps the phases apart) for pairs of different phases (diff 1,
    !> else 0); rref: each side's phase rho0, irho: 1 / rho.
    elemental real(wp) function multiphase_pressure(pi, pj, diff, kk, rrefi, &
                                                    rrefj, irhoi, irhoj) &
        result(pres)
        real(wp), intent(in) :: pi, pj, diff, kk, rrefi, rrefj, irhoi, irhoj
        real(wp) :: psum
        psum = pi + pj
        pres = (psum + diff * kk * abs(rrefi - rrefj) / (rrefi + rrefj) &
                * abs(psum)) * irhoi * irhoj
    end function multiphase_pressure

    !> Owen's mixture viscosity between water and sediment (eq. 18, as
    !> printed): the pair factor 4 nu_w,ij / (1 + C rho_s / rho_w) /
    !> (rho_i + rho_j) times geom (r.grad W / (r^2 + eta^2), wall factor
    !> included), with C the pair's mean solid concentration; sed 1 for
    !> sediment, nuw the water's nu (0 for sediment).  One division.
    elemental real(wp) function owen_viscosity(sedi, sedj, rrefi, rrefj, &
                                               nuwi, nuwj, conci, concj, &
                                               rhobar_inv, geom) result(lam)
        real(wp), intent(in) :: sedi, sedj, rrefi, rrefj, nuwi, nuwj, &
                                conci, concj, rhobar_inv, geom
        real(wp) :: rs, rw
        rs = sedi * rrefi + sedj * rrefj
        rw = max((1 - sedi) * rrefi + (1 - sedj) * rrefj, 1.0e-30_wp)
        lam = 2 * (nuwi + nuwj) * rw * rhobar_inv * geom &
              / (rw + 0.5_wp * (conci + concj) * rs)
    end function owen_viscosity

    !> The transpose part of the mu(I) stress divergence, div(eta grad
    !> v^T): (ws B_i + wj B_j).grad W with B = eta grad v^T / rho^2 of each
    !> side (xx, xz, zx, zz) and the sides' weights ws, wj.
    elemental subroutine transpose_stress(ws, wj, bxxi, bxzi, bzxi, bzzi, &
                                          bxxj, bxzj, bzxj, bzzj, gx, gz, &
                                          tx, tz)
        real(wp), intent(in) :: ws, wj, bxxi, bxzi, bzxi, bzzi, bxxj, bxzj, &
                                bzxj, bzzj, gx, gz
        real(wp), intent(out) :: tx, tz
        tx = (ws * bxxi + wj * bxxj) * gx + (ws * bxzi + wj * bxzj) * gz
        tz = (ws * bzxi + wj * bzxj) * gx + (ws * bzzi + wj * bzzj) * gz
    end subroutine transpose_stress

    !> One pair's XSPH sums: masses mi, mj, the kernel w and rb = 2 /
    !> (rho_i + rho_j); (uxi, wxi) i's sums, (uxj, wxj) j's entries.
    elemental subroutine xsph_pair(dux, duz, mi, mj, w, rb, uxi, wxi, uxj, &
                                   wxj)
        real(wp), intent(in) :: dux, duz, mi, mj, w, rb
        real(wp), intent(inout) :: uxi, wxi, uxj, wxj
        real(wp) :: mjw, miw
        mjw = mj * w * rb
        miw = mi * w * rb
        uxi = uxi - dux * mjw
        wxi = wxi - duz * mjw
        uxj = uxj + dux * miw
        wxj = wxj + duz * miw
    end subroutine xsph_pair

    !> One pair's share of the velocity gradients du_a/dx_b = sum_j V_j
    !> (u_a,j - u_a,i) dW/dx_b (model.md eq. 6-7): (dux, duz) with the wall
    !> side mirrored, V = m / rho; s_ab is i's sum, g_ab j's entry.
    elemental subroutine gradient_pair(dux, duz, vi, vj, gxi, gzi, gxj, gzj, &
                                       sxx, sxz, szx, szz, gxx, gxz, gzx, gzz)
        real(wp), intent(in) :: dux, duz, vi, vj, gxi, gzi, gxj, gzj
        real(wp), intent(inout) :: sxx, sxz, szx, szz, gxx, gxz, gzx, gzz
        sxx = sxx - dux * vj * gxi
        sxz = sxz - dux * vj * gzi
        szx = szx - duz * vj * gxi
        szz = szz - duz * vj * gzi
        gxx = gxx - dux * vi * gxj
        gxz = gxz - dux * vi * gzj
        gzx = gzx - duz * vi * gxj
        gzz = gzz - duz * vi * gzj
    end subroutine gradient_pair
