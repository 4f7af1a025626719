!> Floating (rigid) bodies, as SPHysics2D moves them (guide 2.4.4).
!>
!> A body is a contiguous range of moving boundary particles (its outline)
!> with a mass M, a moment of inertia I about its centre R0, and a
!> translation velocity V and rotation rate Omega about y (the original's
!> sign: u = U + Omega (z - Zc), w = W - Omega (x - Xc)).  Each step the
!> force on every body particle, F_k (a force, not per unit mass, as the
!> original keeps it in ax, az), is summed over the body:
!>   M dV/dt = sum_k F_k + M g,    I dOmega/dt = sum_k (z_k' F_x,k - x_k' F_z,k)
!> (x', z' the offsets from the centre), and the body is advanced by an
!> explicit Euler step of the centre (old velocity), of V and Omega (new
!> force), and of each of its particles along its own velocity, which is
!> then set from the new V and Omega.  The predictor-corrector and
!> symplectic steps do this twice per step with dt/2 (after the predictor
!> and after the corrector), Verlet and Beeman once with dt; as in the
!> original, the bodies stay put during the very first step.
!>
!> The force on a body particle depends on the boundary condition:
!> - dynamic (Dalrymple) boundaries, `celij/self_BC_Dalrymple_FloatingBodies`:
!>   the pressure term of every pair the particle is in (fluid, fixed walls,
!>   other body particles) times the particle's mass, plus the viscous term
!>   as an acceleration (the original adds both to ax: its units are mixed,
!>   kept here so that Case8 runs as the original).  The sweep gives the
!>   sum of both as accelerations (the pairs with moving boundary particles
!>   included, see `sweep`); `body_forces` takes the pressure part out
!>   again and puts it back times the mass.
!> - repulsive (Monaghan) boundaries, `monaghanBC_FloatingBodies`: minus
!>   the repulsive and wall-viscous forces the particle exerts on the fluid
!>   (accumulated by the sweep, `sweep`), and the contact forces against
!>   fixed boundary particles and other bodies: a repulsion along the wall
!>   normal that stiffens sharply within 0.4 h, and Coulomb friction
!>   between parallel faces (static below a sliding speed of 1e-4 c0,
!>   dynamic above twice that, bounded by the non-friction force of the
!>   last move).  The normals of body particles follow each move.
!> The body force is the only gravity a body feels; its specific weight is
!> already in its mass (the generator's M = rho0 sw A), and its buoyancy
!> comes from the fluid's pressure or repulsion on its outline.
!>
!> With single-precision positions (position_precision = 1) the centre and
!> the offsets of the particles from it are held in single precision, as
!> the original's kind_XZ variables; all arithmetic is double.
module floating_bodies
    use, intrinsic :: iso_fortran_env, only: real32
    use kinds, only: wp, ip, WP_BYTES
    use status, only: SPH_OK, SPH_VALUE_ERROR, set_error
    use particles, only: particles_t
    use kernels, only: kernel_eval
    use neighbours, only: cell_grid_t, grid_full_ranges, MAX_FULL_RANGES
    use sweep_plan, only: force_params_t, BC_REPULSIVE
    use sweep, only: rates_t, wall_t
    use boundaries, only: wall_links_t, update_normals, domain_t
    implicit none
    private
    public :: floating_body_t, body_set_t, body_set_prepare, body_forces, &
              body_time_step, move_bodies, body_state, body_set_bytes, &
              body_restart, N_BODY_STATE

    real(wp), parameter :: pi = 3.141592653589793238_wp
    !> Columns of `body_state`.
    integer(ip), parameter :: N_BODY_STATE = 17

    !> One rigid body over particles first..last.
    type :: floating_body_t
        integer(ip) :: first = 1, last = 0
        real(wp) :: mass = 0, inertia = 0   !< M (kg/m) and I about R0
        !> carried for the output files (the original's cylinder
        !> dimensions, density and specific weight)
        real(wp) :: x_size = 0, z_size = 0, density = 0, specific_weight = 0
        real(wp) :: friction = 0            !< Coulomb coefficient
        real(wp) :: xc = 0, zc = 0          !< centre R0
        real(wp) :: u = 0, w = 0, omega = 0 !< V and Omega
        !> the rates of the last move: dV/dt and dOmega/dt
        real(wp) :: udot = 0, wdot = 0, omegadot = 0
        ! -- contact friction (repulsive boundaries) --
        !> friction force summed over this evaluation, and how many of the
        !> body's contacts carry it
        real(wp) :: fx_friction = 0, fz_friction = 0
        integer(ip) :: n_friction = 0
        !> the non-friction force per contact of the last move, which
        !> bounds the static friction of the next evaluation
        real(wp) :: fx_rest = 0, fz_rest = 0
    end type floating_body_t

    !> The bodies of a scene (allocated only in a scene that has some).
    type :: body_set_t
        type(floating_body_t), allocatable :: body(:)
        integer(ip) :: lo = 1, hi = 0           !< all their particles
        integer(ip), allocatable :: body_of(:)  !< (lo:hi) body of a particle
        real(wp), allocatable :: xr(:), zr(:)   !< (lo:hi) offsets from R0
        logical :: single = .false.             !< single-precision positions
        real(wp) :: u_slide = 0   !< sliding speed where friction turns dynamic
        ! -- the neighbours of one body particle, grown on demand --
        integer(ip), allocatable :: jn(:)
        real(wp), allocatable :: dxn(:), dzn(:), rr2n(:), wn(:), fn(:)
    end type body_set_t

contains

    !> Check the bodies against the particles and set their offsets.
    !> Bodies must be added in particle order, each starting right after
    !> the last (as Floating_Bodies.txt lists them), within nbf+1..nb.
    subroutine body_set_prepare(bs, pt, c0, single, stat, errmsg)
        type(body_set_t), intent(inout) :: bs
        type(particles_t), intent(in) :: pt
        real(wp), intent(in) :: c0
        logical, intent(in) :: single
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: k, i
        character(len=300) :: buf
        stat = SPH_OK
        associate (b => bs%body)
            do k = 2, size(b)
                if (b(k)%first /= b(k - 1)%last + 1) then
                    write (buf, '(a,i0,a,i0,a,i0,a,i0,a,i0,a)') &
                        'floating body ', k, ' (particles ', b(k)%first, &
                        '..', b(k)%last, ') must start right after body ', &
                        k - 1, ', which ends at particle ', b(k - 1)%last, &
                        ' (bodies are contiguous, in order)'
                    call set_error(stat, errmsg, SPH_VALUE_ERROR, trim(buf))
                    return
                end if
            end do
            bs%lo = b(1)%first
            bs%hi = b(size(b))%last
        end associate
        bs%single = single
        bs%u_slide = 1.0e-4_wp * c0
        if (allocated(bs%body_of)) deallocate (bs%body_of, bs%xr, bs%zr)
        allocate (bs%body_of(bs%lo:bs%hi), bs%xr(bs%lo:bs%hi), &
                  bs%zr(bs%lo:bs%hi))
        do k = 1, size(bs%body)
            associate (bd => bs%body(k))
                if (bs%single) then
                    bd%xc = round4(bd%xc); bd%zc = round4(bd%zc)
                end if
                do i = bd%first, bd%last
                    bs%body_of(i) = k
                    bs%xr(i) = store(bs, pt%x(i) - bd%xc)
                    bs%zr(i) = store(bs, pt%z(i) - bd%zc)
                end do
            end associate
        end do
        allocate (bs%jn(64), bs%dxn(64), bs%dzn(64), bs%rr2n(64), bs%wn(64), &
                  bs%fn(64))
    end subroutine body_set_prepare

    !> A value as the run holds positions (single or double precision).
    elemental real(wp) function store(bs, v)
        type(body_set_t), intent(in) :: bs
        real(wp), intent(in) :: v
        store = v
        if (bs%single) store = round4(v)
    end function store

    elemental real(wp) function round4(v)
        real(wp), intent(in) :: v
        round4 = real(real(v, real32), wp)
    end function round4

    !> Bytes the body set holds.
    pure real(wp) function body_set_bytes(bs) result(bytes)
        type(body_set_t), intent(in) :: bs
        bytes = 0
        if (.not. allocated(bs%body)) return
        bytes = WP_BYTES * 26 * size(bs%body)
        if (allocated(bs%body_of)) bytes = bytes + 4.0_wp * size(bs%body_of) &
            + WP_BYTES * (size(bs%xr) + size(bs%zr))
        if (allocated(bs%jn)) bytes = bytes + 4.0_wp * size(bs%jn) + WP_BYTES &
            * (size(bs%dxn) + size(bs%dzn) + size(bs%rr2n) + size(bs%wn) &
               + size(bs%fn))
    end function body_set_bytes

    !> The state of each body, one row each: first, last, mass, inertia,
    !> x_size, z_size, density, specific weight, friction, xc, zc, u, w,
    !> omega, udot, wdot, omegadot.
    pure subroutine body_state(bs, out)
        type(body_set_t), intent(in) :: bs
        real(wp), intent(out) :: out(:, :)
        integer(ip) :: k
        out = 0
        if (.not. allocated(bs%body)) return
        do k = 1, min(size(bs%body), size(out, 2))
            associate (b => bs%body(k))
                out(:, k) = [real(b%first, wp), real(b%last, wp), b%mass, &
                             b%inertia, b%x_size, b%z_size, b%density, &
                             b%specific_weight, b%friction, b%xc, b%zc, b%u, &
                             b%w, b%omega, b%udot, b%wdot, b%omegadot]
            end associate
        end do
    end subroutine body_state

    !> The neighbours j of body particle b within 2h (all kinds, b left
    !> out): jn, r_b - r_j, r^2, W and F in the set's batch, nn of them.
    !> grid: a cell grid of the present positions (cells of side 2h/nsub).
    subroutine body_neighbours(bs, pt, fp, grid, b, nn)
        type(body_set_t), intent(inout) :: bs
        type(particles_t), intent(in) :: pt
        type(force_params_t), intent(in) :: fp
        type(cell_grid_t), intent(in) :: grid
        integer(ip), intent(in) :: b
        integer(ip), intent(out) :: nn
        integer(ip) :: lo(MAX_FULL_RANGES), hi(MAX_FULL_RANGES), nr, t, s, &
                       j, cap
        real(wp) :: shift(MAX_FULL_RANGES), xb, drx, drz, rr2
        nn = 0
        if (grid%pcell(b) == 0) return
        call grid_full_ranges(grid, grid%pcell(b), lo, hi, shift, nr)
        cap = sum(max(hi(1:nr) - lo(1:nr) + 1, 0))
        if (cap > size(bs%jn)) then
            deallocate (bs%jn, bs%dxn, bs%dzn, bs%rr2n, bs%wn, bs%fn)
            cap = 2 * cap
            allocate (bs%jn(cap), bs%dxn(cap), bs%dzn(cap), bs%rr2n(cap), &
                      bs%wn(cap), bs%fn(cap))
        end if
        do t = 1, nr
            xb = pt%x(b) - shift(t)
            do s = lo(t), hi(t)
                j = grid%order(s)
                if (j == b) cycle
                drx = xb - pt%x(j)
                drz = pt%z(b) - pt%z(j)
                rr2 = drx * drx + drz * drz
                if (rr2 < fp%kernel%four_h2 .and. rr2 > 1.0e-18_wp) then
                    nn = nn + 1
                    bs%jn(nn) = j
                    bs%dxn(nn) = drx
                    bs%dzn(nn) = drz
                    bs%rr2n(nn) = rr2
                end if
            end do
        end do
        if (nn > 0) call kernel_eval(fp%kernel, nn, bs%rr2n, bs%wn, bs%fn)
    end subroutine body_neighbours

    !> The force on each body particle in the original's form (see the
    !> module doc), written over the sweep's rates%ax, az of body particles;
    !> with repulsive boundaries, also the friction sums of each body.
    !> grid: a cell grid of the present positions (`body_neighbours`).
    subroutine body_forces(bs, pt, fp, grid, r, wall, links, h_swl)
        type(body_set_t), intent(inout) :: bs
        type(particles_t), intent(in) :: pt
        type(force_params_t), intent(in) :: fp
        type(cell_grid_t), intent(in) :: grid
        type(rates_t), intent(inout) :: r
        type(wall_t), intent(in) :: wall
        type(wall_links_t), intent(in) :: links
        real(wp), intent(in) :: h_swl
        integer(ip) :: b, k, j, nn
        real(wp) :: px, pz, prb, prj, ra, rb, pv, fab, fx, fz
        bs%body(:)%fx_friction = 0
        bs%body(:)%fz_friction = 0
        bs%body(:)%n_friction = 0
        do b = bs%lo, bs%hi
            call body_neighbours(bs, pt, fp, grid, b, nn)
            if (fp%bc == BC_REPULSIVE) then
                ! contacts with fixed walls and with the other bodies; a
                ! pair of two bodies once, from its lower index
                do k = 1, nn
                    j = bs%jn(k)
                    if (j > pt%nb) cycle
                    if (j >= bs%lo .and. j <= bs%hi) then
                        if (j < b .or. bs%body_of(j) == bs%body_of(b)) cycle
                    end if
                    call contact_force(bs, pt, fp, wall, links, h_swl, b, j, &
                                       bs%dxn(k), bs%dzn(k), fx, fz)
                    r%ax(b) = r%ax(b) + fx * pt%mass(j)
                    r%az(b) = r%az(b) + fz * pt%mass(j)
                    if (j >= bs%lo .and. j <= bs%hi) then
                        r%ax(j) = r%ax(j) - fx * pt%mass(j)
                        r%az(j) = r%az(j) - fz * pt%mass(j)
                    end if
                end do
            else
                ! the pressure part of the sweep's sum (tensile correction
                ! included), to be taken times the particle's mass
                px = 0; pz = 0
                prb = pt%p(b) / pt%rho(b)**2
                ra = merge(0.01_wp * prb, 0.2_wp * abs(prb), pt%p(b) > 0)
                do k = 1, nn
                    j = bs%jn(k)
                    prj = pt%p(j) / pt%rho(j)**2
                    pv = prb + prj
                    if (fp%kernel%tensile) then
                        rb = merge(0.01_wp * prj, 0.2_wp * abs(prj), pt%p(j) > 0)
                        fab = (bs%wn(k) * fp%kernel%one_over_wdp)**4
                        pv = pv + (ra + rb) * fab
                    end if
                    px = px - pt%mass(j) * pv * bs%fn(k) * bs%dxn(k)
                    pz = pz - pt%mass(j) * pv * bs%fn(k) * bs%dzn(k)
                end do
                r%ax(b) = pt%mass(b) * px + (r%ax(b) - px)
                r%az(b) = pt%mass(b) * pz + (r%az(b) - pz)
            end if
        end do
    end subroutine body_forces

    !> SPHysics2D's repulsive force per unit mass on body particle i from
    !> boundary particle j (fixed, or of another body), along j's normal,
    !> its Coulomb friction included (`monaghanBC_FloatingBodies`, the
    !> boundary-boundary branch): the repulsion (c0^2/2 receding, a damper
    !> 10 c0 u_n approaching) stiffens to q = (5e-4)^2 once i is within
    !> 0.4 h of j's wall (j not a wall end); faces that are not parallel
    !> (|t_i . t_j| < 0.6) do not touch.  Adds the friction force to the
    !> sums of i's body (and, reversed, of j's).  dr = r_i - r_j.
    subroutine contact_force(bs, pt, fp, wall, links, h_swl, i, j, drx, drz, &
                             fx, fz)
        type(body_set_t), intent(inout) :: bs
        type(particles_t), intent(in) :: pt
        type(force_params_t), intent(in) :: fp
        type(wall_t), intent(in) :: wall
        type(wall_links_t), intent(in) :: links
        real(wp), intent(in) :: h_swl
        integer(ip), intent(in) :: i, j
        real(wp), intent(in) :: drx, drz
        real(wp), intent(out) :: fx, fz
        real(wp) :: psi, xpp, delta, prx, q, dux, duz, un, app, eps_z, &
                    eps_dyn, appc, q_fn, facp, fmax, chi, tt, pmu, fac_f, &
                    upar, sgn, f_static, f_dyn, ratio, f_sd, f_temp, ffx, ffz, &
                    h, c0
        integer(ip) :: kb, kj
        fx = 0; fz = 0
        h = fp%kernel%h
        c0 = fp%c0
        psi = drx * wall%xn(j) + drz * wall%zn(j)
        xpp = (drx - psi * wall%xn(j)) * wall%xt(j) &
              + (drz - psi * wall%zn(j)) * wall%zt(j)
        delta = merge(wall%delta_fwd(j), wall%delta_back(j), xpp > 0)
        prx = abs(xpp) / delta
        if (psi > 0) then
            q = psi / (2 * h)
        else if (psi < 0) then
            q = 0.2_wp * abs(psi) / (2 * h)
        else
            q = 0.5e-3_wp
        end if
        if (.not. (q < 1 .and. abs(xpp) < delta)) return
        dux = pt%u(i) - pt%u(j)
        duz = pt%w(i) - pt%w(j)
        un = dux * wall%xn(j) + duz * wall%zn(j)
        if (un > 0) then      ! receding
            app = (0.01_wp * 0.5_wp * c0 * c0 * fp%inv_beta**2 &
                   - c0 * un * fp%inv_beta) / h
        else                  ! approaching: a damper only
            app = -10 * c0 * un * fp%inv_beta / h
        end if
        ! (the original tests j against its own wall neighbours: true
        ! unless j ends a wall)
        if (q < 0.2_wp .and. j /= links%prev(j) .and. j /= links%next(j)) &
            q = (0.5e-3_wp)**2
        eps_z = 1 + (pt%u(j)**2 + pt%w(j)**2) / (2 * fp%gravity * h_swl)
        eps_dyn = 0
        if (un <= 0) eps_dyn = min(40 * abs(un) / c0, 1.0_wp)
        appc = app * (eps_z + eps_dyn)
        q_fn = (1 - q) / sqrt(q)
        facp = 0.5_wp * (1 + cos(pi * prx)) * appc * q_fn * fp%repulsion_scale
        fx = wall%xn(j) * facp
        fz = wall%zn(j) * facp
        ! -- friction between sliding faces --
        fmax = appc * q_fn * fp%repulsion_scale
        chi = 1 - prx
        tt = abs(wall%xt(i) * wall%xt(j) + wall%zt(i) * wall%zt(j))
        kb = bs%body_of(i)
        pmu = bs%body(kb)%friction
        if (tt < 0.6_wp) then
            pmu = 0; fx = 0; fz = 0; fac_f = 0
        else
            fac_f = fmax
        end if
        upar = dux * wall%xt(j) + duz * wall%zt(j)
        sgn = 0
        if (upar > 0) sgn = 1
        if (upar < 0) sgn = -1
        f_static = abs(bs%body(kb)%fx_rest * wall%xt(j) &
                       + bs%body(kb)%fz_rest * wall%zt(j))
        f_dyn = pmu * fac_f * pt%mass(i)
        ratio = abs(upar) / bs%u_slide
        if (ratio < 1) then
            f_temp = -sgn * chi * min(f_dyn, f_static)
        else if (ratio < 2) then
            f_sd = f_static + (f_dyn - f_static) * (ratio - 1)
            f_temp = -sgn * chi * min(f_dyn, f_sd)
        else
            f_temp = -sgn * chi * f_dyn
        end if
        ffx = f_temp * wall%xt(j)
        ffz = f_temp * wall%zt(j)
        bs%body(kb)%fx_friction = bs%body(kb)%fx_friction + ffx
        bs%body(kb)%fz_friction = bs%body(kb)%fz_friction + ffz
        fx = fx + ffx / pt%mass(i)
        fz = fz + ffz / pt%mass(i)
        if (chi > 0.5_wp .and. tt > 0.6_wp) &
            bs%body(kb)%n_friction = bs%body(kb)%n_friction + 1
        if (j >= bs%lo .and. j <= bs%hi) then
            kj = bs%body_of(j)
            bs%body(kj)%fx_friction = bs%body(kj)%fx_friction - ffx
            bs%body(kj)%fz_friction = bs%body(kj)%fz_friction - ffz
            if (chi > 0.5_wp .and. tt > 0.6_wp) &
                bs%body(kj)%n_friction = bs%body(kj)%n_friction + 1
        end if
    end subroutine contact_force

    !> The body particles in SPHysics2D's time-step test: their force per
    !> unit mass competes with the fluid's largest acceleration, their sound
    !> speed and speed with its largest sound speed.  i_fa then indexes
    !> rates%ax (the original then takes the force of a body particle, not
    !> per unit mass, in dt_1: kept); i_fa = 0 if every force is zero.
    pure subroutine body_time_step(bs, pt, r, i_fa, fa_max, cs_max)
        type(body_set_t), intent(in) :: bs
        type(particles_t), intent(in) :: pt
        type(rates_t), intent(in) :: r
        integer(ip), intent(inout) :: i_fa
        real(wp), intent(inout) :: fa_max, cs_max
        integer(ip) :: i
        real(wp) :: fa
        do i = bs%lo, bs%hi
            fa = sqrt(r%ax(i)**2 + r%az(i)**2) / pt%mass(i)
            if (fa >= fa_max) then
                i_fa = i
                fa_max = fa
            end if
            cs_max = max(cs_max, pt%cs(i), sqrt(pt%u(i)**2 + pt%w(i)**2))
        end do
        if (.not. abs(fa_max) > 0) i_fa = 0
    end subroutine body_time_step

    !> Move every body over dt_move from the forces of the last evaluation
    !> (`rigid_body_motion`), its particles with it; then, with repulsive
    !> boundaries, their normals.  gx, gz: the body force per unit mass.
    subroutine move_bodies(bs, pt, r, dt_move, gx, gz, domain, links, wall, &
                           h)
        type(body_set_t), intent(inout) :: bs
        type(particles_t), intent(inout) :: pt
        type(rates_t), intent(in) :: r
        real(wp), intent(in) :: dt_move, gx, gz
        type(domain_t), intent(in) :: domain
        type(wall_links_t), intent(in) :: links
        type(wall_t), intent(inout) :: wall
        real(wp), intent(in) :: h
        integer(ip) :: k, i
        real(wp) :: fx, fz, torque
        do k = 1, size(bs%body)
            associate (b => bs%body(k))
                fx = 0; fz = 0; torque = 0
                do i = b%first, b%last
                    fx = fx + r%ax(i)
                    fz = fz + r%az(i)
                    torque = torque + bs%zr(i) * r%ax(i) - bs%xr(i) * r%az(i)
                end do
                fx = fx + b%mass * gx
                fz = fz + b%mass * gz
                ! the non-friction force per contact, for the next static
                ! friction (the original counts the body force twice when
                ! nothing is in contact; it is then unused)
                if (b%n_friction > 0) then
                    b%fx_rest = (fx - b%fx_friction) / b%n_friction
                    b%fz_rest = (fz - b%fz_friction) / b%n_friction
                else
                    b%fx_rest = fx + b%mass * gx - b%fx_friction
                    b%fz_rest = fz + b%mass * gz - b%fz_friction
                end if
                b%udot = fx / b%mass
                b%wdot = fz / b%mass
                b%omegadot = torque / b%inertia
                b%xc = b%xc + dt_move * b%u
                b%zc = b%zc + dt_move * b%w
                b%u = b%u + dt_move * b%udot
                b%w = b%w + dt_move * b%wdot
                b%omega = b%omega + dt_move * b%omegadot
                if (domain%periodic_x) then
                    if (b%xc > domain%xmax) then
                        b%xc = domain%xmin + (b%xc - domain%xmax)
                    else if (b%xc < domain%xmin) then
                        b%xc = domain%xmax - (domain%xmin - b%xc)
                    end if
                end if
                b%xc = store(bs, b%xc)
                b%zc = store(bs, b%zc)
                do i = b%first, b%last
                    pt%x(i) = store(bs, pt%x(i) + dt_move * pt%u(i))
                    pt%z(i) = store(bs, pt%z(i) + dt_move * pt%w(i))
                    call set_offset(bs, pt, b%xc, b%zc, domain, i)
                    pt%u(i) = b%u + b%omega * bs%zr(i)
                    pt%w(i) = b%w - b%omega * bs%xr(i)
                end do
            end associate
        end do
        if (allocated(wall%xn)) call update_normals(pt, links, h, wall, &
                                                    bs%lo, bs%hi)
    end subroutine move_bodies

    !> The offset of particle i from its body's centre (xc, zc), as the
    !> run holds positions; the particle and the centre on either side of
    !> a period in x: the offset across it.
    subroutine set_offset(bs, pt, xc, zc, domain, i)
        type(body_set_t), intent(inout) :: bs
        type(particles_t), intent(in) :: pt
        real(wp), intent(in) :: xc, zc
        type(domain_t), intent(in) :: domain
        integer(ip), intent(in) :: i
        real(wp) :: half
        bs%xr(i) = store(bs, pt%x(i) - xc)
        bs%zr(i) = store(bs, pt%z(i) - zc)
        if (domain%periodic_x) then
            half = 0.5_wp * domain%length_x
            if (bs%xr(i) > half) then
                bs%xr(i) = store(bs, -((domain%xmax - pt%x(i)) &
                                       + (xc - domain%xmin)))
            else if (-bs%xr(i) > half) then
                bs%xr(i) = store(bs, (pt%x(i) - domain%xmin) &
                                 + (domain%xmax - xc))
            end if
        end if
    end subroutine set_offset

    !> Body k restarted from a run's output files (Floating_Bodies.RESTART
    !> and the PART file, already in pt): its centre, velocity and rotation
    !> rate, the offsets of its particles from the centre taken from their
    !> positions (across the period as in a move), and, as the original's
    !> reader, the rates and the contact-friction state of the last move
    !> zero (the files do not hold them).
    subroutine body_restart(bs, pt, domain, k, xc, zc, u, w, omega)
        type(body_set_t), intent(inout) :: bs
        type(particles_t), intent(in) :: pt
        type(domain_t), intent(in) :: domain
        integer(ip), intent(in) :: k
        real(wp), intent(in) :: xc, zc, u, w, omega
        integer(ip) :: i
        associate (b => bs%body(k))
            b%xc = store(bs, xc); b%zc = store(bs, zc)
            b%u = u; b%w = w; b%omega = omega
            b%udot = 0; b%wdot = 0; b%omegadot = 0
            b%fx_friction = 0; b%fz_friction = 0; b%n_friction = 0
            b%fx_rest = 0; b%fz_rest = 0
            do i = b%first, b%last
                call set_offset(bs, pt, b%xc, b%zc, domain, i)
            end do
        end associate
    end subroutine body_restart
end module floating_bodies
