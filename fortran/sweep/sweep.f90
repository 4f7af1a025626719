!> The pair sweep: rates of change of every particle from its neighbours.
!>
!> For each pair within 2h (visited once, both sides accumulated) this adds
!> the continuity term, the pressure gradient (with Monaghan's tensile
!> correction where the kernel asks for it), the viscous terms, the thermal
!> energy rate and the XSPH velocity correction, as SPHysics2D `ac` does.
!> Boundary-boundary pairs are skipped, as in the original, except in a
!> scene with floating bodies (`fp%floating`): there, as in the original's
!> floating-body sweeps, dynamic boundaries also pair every moving boundary
!> particle with every boundary particle, and repulsive walls take the
!> reaction of their force on the fluid (a force, not per unit mass; see
!> `floating_bodies`).
!>
!> Boundary conditions decide what a fluid-boundary pair does:
!> - dynamic (Dalrymple) boundaries are particles like the fluid: every term;
!> - repulsive (Monaghan-Kos, Rogers-Dalrymple) boundaries only push the
!>   fluid particle along the wall normal and add the wall viscosity
!>   (`repulsive_terms`); the boundary particles themselves do not evolve.
!>
!> Each kind of scene has one pair loop (`pair_loops.inc`) that does the
!> pressure, continuity, energy and XSPH terms together with the physics
!> of that kind, from the pair terms written once in `terms/pair_terms.inc`;
!> the Riemann solvers have theirs in `riemann`.  This module is the
!> machinery around them.
!>
!> Shape of the sweep: the particles are gathered into cell order; for each
!> particle the candidates of its half stencil (contiguous ranges, see
!> `neighbours`) are compacted into a batch of true neighbours, the kernel
!> is evaluated on the batch in one SIMD call, and the scene's pair loop
!> runs over the batch (a scalar loop, see `pair_loops.inc`).  Only about
!> half of the candidates are neighbours, so the physics is never computed
!> for the rest.
!>
!> Threads: the sorted particles are cut into chunks of whole cell rows or
!> columns (`plan_chunks`), and a pair's sums go to its two particles,
!> which lie in one chunk or in two neighbouring ones.  The odd chunks are
!> swept at once, then the even ones, each thread with its own batch
!> (`batch_t`); what a particle appends to a list (the pair list kept for
!> later evaluations, the implicit step's pairs) goes to its chunk
!> (`chunk_t`), and the lists are read chunk after chunk, in the sweep's
!> order.  The chunks depend on the grid, not on the number of threads, so
!> the sums are added in one order and the fields are the same to the last
!> bit on any number of threads (tests/test_threads.py).  This is instead
!> of atomics or per-thread copies of the sums (a reduction over threads
!> would make the last bits depend on their number, and a copy of every
!> sum per thread costs memory traffic the sweep cannot spare).
module sweep
    use threads, only: max_threads, thread_index
    use kinds, only: wp, ip, WP_BYTES
    use status, only: SPH_OK
    use kernels, only: kernel_t, kernel_eval
    use particles, only: particles_t
    use neighbours, only: cell_grid_t, grid_build, grid_ranges, MAX_RANGES
    use build_options, only: OPTIONAL_PHYSICS
    use riemann, only: RIEMANN_NONE, RIEMANN_VILA, NSLOPE, VILA_SCRATCH, &
                       vila_terms, parshikov_terms
    use sweep_plan, only: force_params_t, BC_REPULSIVE, SWEEP_WATER, &
                          SWEEP_LAMINAR, SWEEP_SPS, SWEEP_RIEMANN, &
                          SWEEP_RIEMANN_SPS, SWEEP_GRANULAR, SWEEP_TWO_PHASE
    use rheology, only: granular_viscosity
    use linear_solve, only: stiff_system_t, system_bytes
    use mdbc, only: mdbc_walls
    implicit none
    private
    public :: rates_t, sweep_work_t, wall_t, rates_alloc, compute_rates, &
              implicit_work_bytes, sweep_scratch_bytes, pair_list_kept, &
              pair_list_positions, remake_pair_list

    !> skin of the pair list kept between evaluations, as a fraction of 2h
    !> (`compute_rates`); of 0.05, 0.1 and 0.2 the smallest ran Case1 and
    !> Case3 in the fewest instructions
    real(wp), parameter :: LIST_SKIN = 0.05_wp
    !> the sweep's chunks of cell rows or columns (`plan_chunks`): enough
    !> for any thread count to balance, few enough that their lists stay
    !> long
    integer(ip), parameter :: SWEEP_CHUNKS = 64

    !> Normals of repulsive boundary particles (original order, 1..nb).
    type :: wall_t
        real(wp), allocatable :: xn(:), zn(:)   !< unit normal, into the fluid
        real(wp), allocatable :: xt(:), zt(:)   !< unit tangent
        !> distance to the previous and to the next boundary particle
        real(wp), allocatable :: delta_back(:), delta_fwd(:)
    end type wall_t

    !> Rates in the original particle order.
    type :: rates_t
        real(wp), allocatable :: ax(:), az(:)   !< interaction acceleration
        real(wp), allocatable :: ar(:)          !< d rho / dt
        real(wp), allocatable :: ux(:), wx(:)   !< XSPH sums (times -1)
        real(wp), allocatable :: ate(:)         !< thermal energy rate
        !> velocity gradients du/dx, du/dz, dw/dx, dw/dz (only if wanted)
        real(wp), allocatable :: dudx(:), dudz(:), dwdx(:), dwdz(:)
        !> multi-phase: solid concentration around each particle (eq. 19)
        real(wp), allocatable :: conc(:)
        !> kernel correction: sum_j V_j W_ij over fluid neighbours
        real(wp), allocatable :: swab(:)
        !> vorticity du/dz - dw/dx (i_vort, at output steps only)
        real(wp), allocatable :: vort(:)
        !> Vila's form: volume rate of each particle (ax, az, ar and ate are
        !> then momentum, mass and total-energy rates per volume)
        real(wp), allocatable :: av(:)
        !> Riemann solvers with TVD: this evaluation's gradients for the
        !> next one's reconstruction (riemann's NSLOPE per particle)
        real(wp), allocatable :: slopes(:, :)
        !> mDBC: the density each wall particle took from its ghost
        real(wp), allocatable :: rho_wall(:)
        real(wp) :: visc_dt = 0   !< max of v_ij.r_ij / (r^2 + eta^2)
    end type rates_t

    !> Scratch of `implicit_viscous_step` by sorted particle (sized to the
    !> particles, reallocated only when their number changes), and its
    !> linear system.
    type :: implicit_work_t
        real(wp), allocatable :: v0(:, :)   !< u* or the given velocity
        real(wp), allocatable :: dv(:, :)   !< explicit pairs' momentum
        real(wp), allocatable :: dsum(:)    !< sum of kappa (by the sweep)
        integer(ip), allocatable :: idx(:)  !< unknown of a stiff particle
        integer(ip), allocatable :: node(:), fill(:), fill_up(:)
        logical, allocatable :: fluid(:)
        type(stiff_system_t) :: sys
    end type implicit_work_t

    !> One thread's batch: the neighbours of the particle it sweeps.
    type :: batch_t
        real(wp), allocatable :: dxb(:), dzb(:), rr2b(:), wb(:), fb(:), tb(:)
        integer(ip), allocatable :: jb(:)
        !> fluid-boundary pairs of a repulsive-boundary scene
        integer(ip), allocatable :: jw(:)
        real(wp), allocatable :: dxw(:), dzw(:)   !< r_s - r_j of those pairs
        !> the batch's kernel gradients as the i side (gxi, gzi) and the j
        !> side (gxj, gzj) of each pair see them: F r_ij, or L F r_ij
        real(wp), allocatable :: gxi(:), gzi(:), gxj(:), gzj(:)
        !> Vila's batch scratch (VILA_SCRATCH columns of the batch size)
        real(wp), allocatable :: rbuf(:)
    end type batch_t

    !> A chunk of the sweep: whole cell rows, at least nsub of them, or
    !> whole cell columns, at least 2 nsub of them (`plan_chunks`).  What
    !> its particles append goes to the chunk, so that chunks can be swept
    !> at once and the lists, read chunk after chunk, are in the sweep's
    !> order.
    type :: chunk_t
        !> its cell rows or columns lane0..lane1 (from 0); rows: the sorted
        !> particles first..last
        integer(ip) :: lane0 = 0, lane1 = -1, first = 1, last = 0
        integer(ip) :: np = 0   !< its particles
        !> the pair list's candidates of its particles (`sweep_work_t`)
        integer(ip) :: npl = 0
        integer(ip), allocatable :: pl_j(:)
        !> a periodic grid: the shift of each entry's x (0 or the period)
        real(wp), allocatable :: pl_sx(:)
        !> implicit granular viscosity: the pairs (sorted indices) of the
        !> last sweep and their coefficients kappa (without dt)
        integer(ip) :: npair = 0
        integer(ip), allocatable :: vpi(:), vpj(:)
        real(wp), allocatable :: vpk(:)
    end type chunk_t

    !> Cell-sorted copies of the fields a sweep reads, and its batches.
    type :: sweep_work_t
        type(cell_grid_t) :: grid
        real(wp), allocatable :: x(:), z(:), u(:), w(:), rho(:), pr(:), &
                                 p(:), m(:), cs(:)
        real(wp), allocatable :: fl(:)   !< 1 for fluid, 0 for boundary
        !> `laminar_loop`, `sps_loop`, and `water_loop` with a tensile
        !> kernel: each particle's tensile coefficient R (Monaghan 2000; 0
        !> for kernels without the correction)
        real(wp), allocatable :: rt(:)
        !> floating bodies, dynamic boundaries: 0 for fixed boundary
        !> particles, 1 for the others (which pair with every particle)
        real(wp), allocatable :: el(:)
        real(wp), allocatable :: ax(:), az(:), ar(:), ux(:), wx(:), ate(:)
        ! -- SPS and gradients, allocated only when used --
        real(wp), allocatable :: txx(:), txz(:), tzz(:)
        real(wp), allocatable :: gxx(:), gxz(:), gzx(:), gzz(:)
        real(wp), allocatable :: eta(:)   !< granular apparent viscosity
        !> single-phase granular: |gamma_dot| of the last evaluation
        real(wp), allocatable :: gam(:)
        !> granular_full: eta grad v^T / rho^2 (xx, xz, zx, zz) per particle
        real(wp), allocatable :: bxx(:), bxz(:), bzx(:), bzz(:)
        real(wp), allocatable :: sw(:)    !< kernel correction sums
        real(wp), allocatable :: vt(:)    !< vorticity sums
        ! -- Riemann solvers: total energy per volume (Vila) or specific
        !    thermal energy (Parshikov), volume, volume rate, lagged and new
        !    gradients (TVD)
        real(wp), allocatable :: en(:), vol(:), av(:), sl(:, :), gs(:, :)
        !> kernel gradient correction: L = M^-1 of each sorted particle
        !> (l11, l12, l21, l22 in the columns)
        real(wp), allocatable :: lm(:, :)
        ! -- multi-phase: phase code, its rho0, sediment flag (1/0), the
        !    water viscosity nu (0 for sediment), concentration and its
        !    sums, 1 / rho
        real(wp), allocatable :: ph(:), rref(:), sed(:), nuw(:), conc(:), &
                                 cw(:), cd(:), irho(:)
        !> one batch scratch per thread (`batch_t`), all of size batch_size
        integer(ip) :: batch_size = 0
        type(batch_t), allocatable :: bt(:)
        !> the sweep's chunks of cell rows or columns (`plan_chunks`), each with
        !> what its particles append: the pair list and the implicit pairs
        integer(ip) :: nchunk = 0
        logical :: by_columns = .false.
        type(chunk_t), allocatable :: ch(:)
        ! -- the pair list kept from the evaluation that made it for the
        !    ones after (`compute_rates`): for each sorted particle s of chunk c
        !    the candidates j within 2h + skin of it (kinds that pair) are
        !    ch(c)%pl_j(pl_start(s) : pl_end(s)); xl, zl the positions the
        !    list was made at, nl the particles in the sweep then
        logical :: list_ok = .false.
        !> the last evaluation took its pairs from the list, so the grid is
        !> of the positions the list was made at, not of the present ones
        !> (a search outside the sweep builds its own: `evaluate`)
        logical :: grid_stale = .false.
        integer(ip) :: nl = 0
        real(wp) :: list_r2 = 0     !< (2h + skin)^2
        real(wp) :: list_move2 = 0  !< (skin / 2)^2
        integer(ip), allocatable :: pl_start(:), pl_end(:)
        real(wp), allocatable :: xl(:), zl(:)
        !> `implicit_viscous_step`'s arrays, kept between steps
        type(implicit_work_t) :: iv
    end type sweep_work_t

contains

    pure subroutine rates_alloc(r, np, gradients)
        type(rates_t), intent(inout) :: r
        integer(ip), intent(in) :: np
        logical, intent(in) :: gradients
        allocate (r%ax(np), r%az(np), r%ar(np), r%ux(np), r%wx(np), &
                  r%ate(np), source=0.0_wp)
        if (gradients) allocate (r%dudx(np), r%dudz(np), r%dwdx(np), &
                                 r%dwdz(np), source=0.0_wp)
        allocate (r%conc(0), r%swab(0), r%vort(0), r%av(0), r%slopes(0, 0), &
                  r%rho_wall(0))
        r%visc_dt = 0
    end subroutine rates_alloc

    !> Zeroed rates of all particles, then the sum over all pairs.
    !>
    !> `tau` (3, np): SPS stress over density (xx, xz, zz) of each particle,
    !> for SPS scenes; `wall`: the normals, for repulsive boundaries; `eta`:
    !> the apparent dynamic viscosity of each particle, granular scenes;
    !> multi-phase scenes: `phase` (0 boundary, 1.. fluid phases) and per
    !> phase `rho_ref`, `sediment` (1/0) and `nu_water` (0 for sediment).
    !> Riemann solvers: `vol` the particle volumes, `energy` the total
    !> energy per volume (Vila) or the specific thermal energy (Parshikov),
    !> `slopes` the gradients of the last evaluation (TVD).
    subroutine compute_rates(pt, fp, work, r, stat, errmsg, tau, wall, eta, &
                             phase, rho_ref, sediment, nu_water, vorticity, &
                             vol, energy, slopes, btr, gam, ghosts)
        type(particles_t), intent(in) :: pt
        type(force_params_t), intent(in) :: fp
        type(sweep_work_t), intent(inout) :: work
        type(rates_t), intent(inout) :: r
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        real(wp), intent(in), optional :: tau(:, :)
        type(wall_t), intent(in), optional :: wall
        real(wp), intent(in), optional :: eta(:)
        integer(ip), intent(in), optional :: phase(:)
        real(wp), intent(in), optional :: rho_ref(:), sediment(:), nu_water(:)
        !> also the vorticity of fluid particles (SPHysics' i_vort)
        logical, intent(in), optional :: vorticity
        real(wp), intent(in), optional :: vol(:), energy(:), slopes(:, :)
        !> granular_full: eta grad v^T / rho^2 of each particle (4, np)
        real(wp), intent(in), optional :: btr(:, :)
        !> single-phase granular: |gamma_dot| of each particle (last
        !> evaluation), for the basal friction of wall pairs
        real(wp), intent(in), optional :: gam(:)
        !> mDBC: from each wall particle to its ghost (2, nb)
        real(wp), intent(in), optional :: ghosts(:, :)
        integer(ip) :: s, i, n, k, c, parity, tid
        integer(ip) :: list_mode   ! 0 grid only, 1 grid + make the list, 2 list
        real(wp) :: visc_dt
        logical :: vort
        vort = .false.
        if (present(vorticity)) vort = vorticity
        stat = SPH_OK
        ! An evaluation takes its pairs from the list an earlier one made
        ! of the candidates within 2h + skin, in that one's cell order,
        ! while no particle has moved by skin / 2 since (then every pair
        ! now within 2h is in it; the sweep tests 2h as always): the same
        ! pairs, with no grid to build and no cells to search.  The list
        ! and the cell order it was made in decide the order of each
        ! particle's sums, so a checkpoint keeps the positions the list was
        ! made at (`pair_list_positions`), from which a restart makes the
        ! same list (`remake_pair_list`); a state set from outside drops it
        ! (`list_ok`).  On a periodic grid each entry keeps the shift of its
        ! range.  Not with the kernel gradient correction (its own search).
        list_mode = 0
        if (pair_list_kept(fp, work)) then
            list_mode = 1
            if (work%list_ok) then
                if (list_still_valid(work, pt)) list_mode = 2
            end if
        end if
        work%grid_stale = list_mode == 2
        if (list_mode /= 2) then
            work%list_ok = .false.
            call grid_build(work%grid, pt%x, pt%z, pt%iflag, 2 * fp%kernel%h, &
                            stat, errmsg)
            if (stat /= SPH_OK) return
        end if
        n = work%grid%n
        call ensure_work(work, pt%np, fp%sps, fp%gradients, fp%granular)
        ! (copies, one entry each: the same bits on any number of threads;
        ! the sums zeroed in the same pass)
        !$omp parallel do schedule(static) private(i)
        do s = 1, n
            i = work%grid%order(s)
            work%x(s) = pt%x(i)
            work%z(s) = pt%z(i)
            work%u(s) = pt%u(i)
            work%w(s) = pt%w(i)
            work%rho(s) = pt%rho(i)
            work%p(s) = pt%p(i)
            work%pr(s) = pt%p(i) / (pt%rho(i) * pt%rho(i))
            work%m(s) = pt%mass(i)
            work%cs(s) = pt%cs(i)
            work%fl(s) = merge(1.0_wp, 0.0_wp, i > pt%nb)
            work%ax(s) = 0; work%az(s) = 0; work%ar(s) = 0
            work%ux(s) = 0; work%wx(s) = 0; work%ate(s) = 0
        end do
        call ensure_batches(work, fp)
        if (present(ghosts)) then
            ! the walls' state from their ghosts, before anything reads it
            if (size(r%rho_wall) /= size(ghosts, 2)) then
                deallocate (r%rho_wall)
                allocate (r%rho_wall(size(ghosts, 2)), source=0.0_wp)
            end if
            call mdbc_walls(work%grid, fp%kernel, fp%wall_eos, fp%mdbc, &
                            fp%multiphase, (2 * work%grid%nsub + 1)**2 &
                            * work%grid%max_occupancy + 8, work%x(1:n), &
                            work%z(1:n), work%u(1:n), work%w(1:n), &
                            work%rho(1:n), work%p(1:n), work%pr(1:n), &
                            work%cs(1:n), work%m(1:n), work%fl(1:n), ghosts, &
                            r%rho_wall)
        end if
        if (any(sweep_kind(fp) == [SWEEP_LAMINAR, SWEEP_SPS]) .or. &
            (sweep_kind(fp) == SWEEP_WATER .and. fp%kernel%tensile)) then
            if (.not. allocated(work%rt)) allocate (work%rt(pt%np))
            call tensile_coefficients(fp%kernel%tensile, n, work%pr, work%p, &
                                      work%rt)
        end if
        if (fp%granular) then
            !$omp parallel do schedule(static)
            do s = 1, n
                work%eta(s) = eta(work%grid%order(s))
            end do
        end if
        if (present(gam) .and. .not. fp%multiphase) then
            if (.not. allocated(work%gam)) allocate (work%gam(pt%np))
            !$omp parallel do schedule(static)
            do s = 1, n
                work%gam(s) = gam(work%grid%order(s))
            end do
        end if
        if (fp%kind == SWEEP_GRANULAR .and. .not. allocated(work%bxx)) then
            ! (zero for the laminar form, granular_form 1: the pair loop
            ! takes them as it takes the full form's)
            allocate (work%bxx(pt%np), work%bxz(pt%np), work%bzx(pt%np), &
                      work%bzz(pt%np), source=0.0_wp)
        end if
        if (fp%granular_full) then
            !$omp parallel do schedule(static) private(i)
            do s = 1, n
                i = work%grid%order(s)
                work%bxx(s) = btr(1, i); work%bxz(s) = btr(2, i)
                work%bzx(s) = btr(3, i); work%bzz(s) = btr(4, i)
            end do
        end if
        call pairing_kinds(work, fp, pt%nbf)
        if (vort) then
            if (.not. allocated(work%vt)) allocate (work%vt(pt%np))
            work%vt(1:n) = 0
        end if
        if (fp%kernel_sums) then
            if (.not. allocated(work%sw)) allocate (work%sw(pt%np))
            work%sw(1:n) = 0
            if (size(r%swab) /= pt%np) then
                deallocate (r%swab)
                allocate (r%swab(pt%np), source=0.0_wp)
            end if
        end if
        if (fp%multiphase) then
            if (.not. allocated(work%ph)) allocate (work%ph(pt%np), &
                work%rref(pt%np), work%sed(pt%np), work%nuw(pt%np), &
                work%conc(pt%np), work%cw(pt%np), work%cd(pt%np), &
                work%irho(pt%np))
            if (size(r%conc) /= pt%np) then
                deallocate (r%conc)
                allocate (r%conc(pt%np), source=0.0_wp)
            end if
            !$omp parallel do schedule(static) private(i, k)
            do s = 1, n
                i = work%grid%order(s)
                k = phase(i)
                work%ph(s) = k
                work%rref(s) = rho_ref(max(k, 1))
                work%sed(s) = sediment(max(k, 1)) * merge(1, 0, k > 0)
                work%nuw(s) = nu_water(max(k, 1)) * merge(1, 0, k > 0)
                work%conc(s) = r%conc(i)
                work%irho(s) = 1 / work%rho(s)
                work%cw(s) = 0; work%cd(s) = 0
            end do
        end if
        if (fp%rs%solver /= RIEMANN_NONE) call gather_riemann(work, fp, pt%np, &
                                                           r, vol, energy, slopes)
        if (fp%sps) then
            !$omp parallel do schedule(static) private(i)
            do s = 1, n
                i = work%grid%order(s)
                work%txx(s) = tau(1, i)
                work%txz(s) = tau(2, i)
                work%tzz(s) = tau(3, i)
            end do
        end if
        if (fp%gradients) then
            !$omp parallel do simd schedule(static)
            do s = 1, n
                work%gxx(s) = 0; work%gxz(s) = 0
                work%gzx(s) = 0; work%gzz(s) = 0
            end do
        end if
        if (list_mode /= 2) call plan_chunks(work)
        if (fp%kgc) call kgc_matrices(work, work%bt(1), fp)
        if (fp%viscous_implicit) then
            ! each particle's sum of kappa, gathered with the pairs
            call implicit_reserve(work%iv, n)
            work%iv%dsum = 0
        end if
        if (list_mode == 1) call list_begin(work, fp)
        ! Chunks of one parity touch disjoint particles (`plan_chunks`):
        ! the odd ones are swept at once, then the even ones.  Each
        ! particle's sums are added in the same order for any number of
        ! threads, one included.
        visc_dt = r%visc_dt
        !$omp parallel default(shared) private(tid, parity, c) &
        !$omp& reduction(max:visc_dt)
        tid = thread_index()
        do parity = 1, 2
            !$omp do schedule(dynamic, 1)
            do c = parity, work%nchunk, 2
                work%ch(c)%npair = 0
                call sweep_chunk(work, work%bt(tid), c, fp, visc_dt, vort, &
                                 list_mode, wall)
            end do
            !$omp end do
        end do
        !$omp end parallel
        r%visc_dt = visc_dt
        if (list_mode == 1) call list_end(work, n)
        ! (a particle out of the sweep has zero rates; when all are in it,
        ! the scatter writes every entry)
        if (n < pt%np) then
            r%ax = 0; r%az = 0; r%ar = 0; r%ux = 0; r%wx = 0; r%ate = 0
        end if
        !$omp parallel do schedule(static) private(i)
        do s = 1, n
            i = work%grid%order(s)
            r%ax(i) = work%ax(s)
            r%az(i) = work%az(s)
            r%ar(i) = work%ar(s)
            r%ux(i) = work%ux(s)
            r%wx(i) = work%wx(s)
            r%ate(i) = work%ate(s)
        end do
        if (fp%rs%solver /= RIEMANN_NONE) call scatter_riemann(work, fp, r)
        if (fp%kernel_sums) then
            r%swab = 0
            !$omp parallel do schedule(static)
            do s = 1, n
                r%swab(work%grid%order(s)) = work%sw(s)
            end do
        end if
        if (vort) then
            if (size(r%vort) /= pt%np) then
                deallocate (r%vort)
                allocate (r%vort(pt%np))
            end if
            r%vort = 0
            !$omp parallel do schedule(static)
            do s = 1, n
                r%vort(work%grid%order(s)) = work%vt(s)
            end do
        end if
        if (fp%multiphase) then
            if (n < pt%np) r%conc = 0
            !$omp parallel do schedule(static) private(i)
            do s = 1, n
                i = work%grid%order(s)
                if (work%cw(s) > 0) then
                    r%conc(i) = work%cd(s) / work%cw(s)
                else
                    r%conc(i) = 0
                end if
            end do
        end if
        if (fp%gradients) then
            if (n < pt%np) then
                r%dudx = 0; r%dudz = 0; r%dwdx = 0; r%dwdz = 0
            end if
            !$omp parallel do schedule(static) private(i)
            do s = 1, n
                i = work%grid%order(s)
                r%dudx(i) = work%gxx(s)
                r%dudz(i) = work%gxz(s)
                r%dwdx(i) = work%gzx(s)
                r%dwdz(i) = work%gzz(s)
            end do
        end if
    end subroutine compute_rates

    !> Sorted copies of the Riemann solvers' inputs; their sums zeroed.
    subroutine gather_riemann(work, fp, np, r, vol, energy, slopes)
        type(sweep_work_t), intent(inout) :: work
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: np
        type(rates_t), intent(inout) :: r
        real(wp), intent(in) :: vol(:), energy(:)
        real(wp), intent(in), optional :: slopes(:, :)
        integer(ip) :: s, i, n
        n = work%grid%n
        if (.not. allocated(work%en)) then
            allocate (work%en(np), work%vol(np))
            if (fp%rs%solver == RIEMANN_VILA) allocate (work%av(np))
            ! without TVD the slopes are never read: one column to pass
            if (fp%rs%tvd) then
                allocate (work%sl(NSLOPE, np), work%gs(NSLOPE, np))
            else
                allocate (work%sl(NSLOPE, 1), work%gs(NSLOPE, 1), source=0.0_wp)
            end if
            if (fp%rs%solver /= RIEMANN_VILA) allocate (work%av(1))
        end if
        do s = 1, n
            i = work%grid%order(s)
            work%en(s) = energy(i)
            work%vol(s) = vol(i)
        end do
        if (fp%rs%solver == RIEMANN_VILA) then
            work%av(1:n) = 0
            if (size(r%av) /= np) then
                deallocate (r%av)
                allocate (r%av(np), source=0.0_wp)
            end if
        end if
        if (fp%rs%tvd) then
            do s = 1, n
                work%sl(:, s) = slopes(:, work%grid%order(s))
            end do
            work%gs(:, 1:n) = 0
            if (size(r%slopes, 2) /= np) then
                deallocate (r%slopes)
                allocate (r%slopes(NSLOPE, np), source=0.0_wp)
            end if
        end if
    end subroutine gather_riemann

    !> The Riemann solvers' sums back in the original order.
    subroutine scatter_riemann(work, fp, r)
        type(sweep_work_t), intent(in) :: work
        type(force_params_t), intent(in) :: fp
        type(rates_t), intent(inout) :: r
        integer(ip) :: s
        if (fp%rs%solver == RIEMANN_VILA) then
            if (work%grid%n < size(r%av)) r%av = 0
            do s = 1, work%grid%n
                r%av(work%grid%order(s)) = work%av(s)
            end do
        end if
        if (fp%rs%tvd) then
            if (work%grid%n < size(r%slopes, 2)) r%slopes = 0
            do s = 1, work%grid%n
                r%slopes(:, work%grid%order(s)) = work%gs(:, s)
            end do
        end if
    end subroutine scatter_riemann

    subroutine ensure_work(work, np, sps, gradients, granular)
        type(sweep_work_t), intent(inout) :: work
        integer(ip), intent(in) :: np
        logical, intent(in) :: sps, gradients, granular
        if (.not. allocated(work%x)) then
            allocate (work%x(np), work%z(np), work%u(np), work%w(np), &
                      work%rho(np), work%pr(np), work%p(np), work%m(np), &
                      work%cs(np), work%fl(np), work%ax(np), work%az(np), &
                      work%ar(np), work%ux(np), work%wx(np), work%ate(np))
        end if
        if (sps .and. .not. allocated(work%txx)) then
            allocate (work%txx(np), work%txz(np), work%tzz(np))
        end if
        if (granular .and. .not. allocated(work%eta)) allocate (work%eta(np))
        if (gradients .and. .not. allocated(work%gxx)) then
            allocate (work%gxx(np), work%gxz(np), work%gzx(np), work%gzz(np))
        end if
    end subroutine ensure_work

    !> A batch scratch for each thread of the next parallel region, of the
    !> largest batch of the grid: all candidates of nsub + 1 + nsub
    !> (2 nsub + 1) cells.
    subroutine ensure_batches(work, fp)
        type(sweep_work_t), intent(inout) :: work
        type(force_params_t), intent(in) :: fp
        integer(ip) :: t, cap, nthreads
        cap = (2 * work%grid%nsub**2 + 2 * work%grid%nsub + 1) &
              * work%grid%max_occupancy + 8
        nthreads = max_threads()
        if (allocated(work%bt)) then
            if (work%batch_size >= cap .and. size(work%bt) >= nthreads) return
            deallocate (work%bt)
        end if
        work%batch_size = max(cap, work%batch_size)
        allocate (work%bt(nthreads))
        do t = 1, nthreads
            associate (b => work%bt(t), m => work%batch_size)
                allocate (b%jb(m), b%jw(m), b%dxw(m), b%dzw(m), b%dxb(m), &
                          b%dzb(m), b%rr2b(m), b%wb(m), b%fb(m), b%gxi(m), &
                          b%gzi(m))
                if (fp%kgc) allocate (b%gxj(m), b%gzj(m))
                ! the batch of tensile terms: the granular and two-phase
                ! loops' (the others read each particle's coefficient)
                if (any(sweep_kind(fp) == [SWEEP_GRANULAR, SWEEP_TWO_PHASE])) &
                    allocate (b%tb(m))
                if (fp%rs%solver == RIEMANN_VILA) &
                    allocate (b%rbuf(VILA_SCRATCH * m))
            end associate
        end do
    end subroutine ensure_batches

    !> The sweep's chunks: whole cell rows, at least nsub each, or (for a
    !> grid more than twice as wide as tall, not periodic) whole cell
    !> columns, at least 2 nsub each; about n / SWEEP_CHUNKS particles in
    !> each (what is left at the end joins the last chunk).  A particle's
    !> candidates lie in its own row and the nsub rows above, within nsub
    !> columns, so a chunk writes only to itself and to its neighbours'
    !> rows or columns next to it: chunks of one parity never write to
    !> the same particle.  (Columns balance a long shallow tank, which has
    !> few rows, across threads.)  The plan depends on the grid alone,
    !> never on the number of threads.
    subroutine plan_chunks(work)
        type(sweep_work_t), intent(inout) :: work
        integer(ip) :: goal, lane, lanes, minw, c, first, count, k, row, nlane
        associate (g => work%grid)
            goal = max(g%n / SWEEP_CHUNKS, 1_ip)
            if (.not. allocated(work%ch)) allocate (work%ch(SWEEP_CHUNKS + 1))
            work%by_columns = g%ncx > 2 * g%ncz .and. .not. g%periodic_x
            if (work%by_columns) then
                nlane = g%ncx; minw = 2 * g%nsub
            else
                nlane = g%ncz; minw = g%nsub
            end if
            c = 0; lanes = 0; first = 0; count = 0
            do lane = 0, nlane - 1
                if (work%by_columns) then
                    do row = 0, g%ncz - 1
                        k = row * g%ncx + lane + 1
                        count = count + g%cell_end(k) - g%cell_end(k - 1)
                    end do
                else
                    count = count + g%cell_end((lane + 1) * g%ncx) &
                            - g%cell_end(lane * g%ncx)
                end if
                lanes = lanes + 1
                if (lanes < minw .or. count < goal) cycle
                call add_chunk(first, lane, count)
                first = lane + 1; lanes = 0; count = 0
            end do
            if (c == 0) then
                call add_chunk(0, nlane - 1, count)
            else if (lanes > 0) then
                ! the lanes left join the last chunk
                c = c - 1
                call add_chunk(work%ch(c + 1)%lane0, nlane - 1, &
                               work%ch(c + 1)%np + count)
            end if
            work%nchunk = c
        end associate
    contains
        !> Chunk c + 1: lanes a..b (rows or columns from 0), m particles.
        subroutine add_chunk(a, b, m)
            integer(ip), intent(in) :: a, b, m
            type(chunk_t), allocatable :: tmp(:)
            c = c + 1
            if (c > size(work%ch)) then
                allocate (tmp(2 * size(work%ch)))
                tmp(1:size(work%ch)) = work%ch
                call move_alloc(tmp, work%ch)
            end if
            work%ch(c)%np = m
            work%ch(c)%lane0 = a; work%ch(c)%lane1 = b
            if (.not. work%by_columns) then
                work%ch(c)%first = work%grid%cell_end(a * work%grid%ncx) + 1
                work%ch(c)%last = work%grid%cell_end((b + 1) * work%grid%ncx)
            end if
        end subroutine add_chunk
    end subroutine plan_chunks

    !> Sweep the particles of chunk c in its order (`plan_chunks`): whole
    !> cell rows, or row by row the cells of its columns.
    subroutine sweep_chunk(work, b, c, fp, visc_dt, vort, list_mode, wall)
        type(sweep_work_t), intent(inout), target :: work
        type(batch_t), intent(inout), target :: b
        integer(ip), intent(in) :: c
        type(force_params_t), intent(in) :: fp
        real(wp), intent(inout) :: visc_dt
        logical, intent(in) :: vort
        integer(ip), intent(in) :: list_mode   !< as `sweep_particle`'s
        type(wall_t), intent(in), optional :: wall
        integer(ip) :: s, row, k
        if (list_mode == 1 .or. list_mode == 3) work%ch(c)%npl = 0
        if (work%by_columns) then
            do row = 0, work%grid%ncz - 1
                k = row * work%grid%ncx
                do s = work%grid%cell_end(k + work%ch(c)%lane0) + 1, &
                       work%grid%cell_end(k + work%ch(c)%lane1 + 1)
                    call sweep_particle(work, b, work%ch(c), fp, s, visc_dt, &
                                        vort, list_mode, wall)
                end do
            end do
        else
            do s = work%ch(c)%first, work%ch(c)%last
                call sweep_particle(work, b, work%ch(c), fp, s, visc_dt, vort, &
                                    list_mode, wall)
            end do
        end if
    end subroutine sweep_chunk

    !> All pair terms between sorted particle s and its forward candidates.
    subroutine sweep_particle(work, b, ch, fp, s, visc_dt, vort, list_mode, &
                              wall)
        type(sweep_work_t), intent(inout), target :: work
        type(batch_t), intent(inout), target :: b   !< this thread's
        type(chunk_t), intent(inout) :: ch          !< the chunk of s
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s
        real(wp), intent(inout) :: visc_dt
        logical, intent(in) :: vort
        !> 0: the grid's candidates; 1: those, and the list made of them;
        !> 2: the list's (`compute_rates`); 3: the list alone, no sums
        !> (`remake_pair_list`)
        integer(ip), intent(in) :: list_mode
        type(wall_t), intent(in), optional :: wall
        integer(ip) :: lo(MAX_RANGES), hi(MAX_RANGES), t, nr, nbat, nwall, nl, &
                       kind
        real(wp) :: acc(6), shift(MAX_RANGES)
        !> the j side's kernel gradients: the i side's unless corrected (one
        !> call site per term keeps them inlined, which was 8 % on Case3)
        real(wp), pointer, contiguous :: gxj(:), gzj(:)
        !> which particles pair (`gather_neighbours`)
        real(wp), pointer, contiguous :: kinds(:)
        !> the tensile coefficients `water_loop` reads
        real(wp), pointer, contiguous :: rt(:)
        nbat = 0
        nwall = 0
        ! (dynamic boundaries with floating bodies: work%el in place of
        ! work%fl, moving boundary pairs too)
        kinds => work%fl
        if (fp%floating .and. fp%bc /= BC_REPULSIVE) kinds => work%el
        if (list_mode == 2) then
            call gather_list(fp%kernel%four_h2, s, work%pl_start(s), &
                             work%pl_end(s), ch%pl_j, ch%pl_sx, &
                             work%grid%periodic_x, work%x, work%z, b%jb, &
                             b%dxb, b%dzb, b%rr2b, nbat)
        else
            call grid_ranges(work%grid, s, lo, hi, shift, nr)
            if (list_mode == 1 .or. list_mode == 3) then
                call list_reserve(ch, sum(max(hi(1:nr) - lo(1:nr) + 1, 0)), &
                                  work%grid%periodic_x)
                nl = ch%npl
                work%pl_start(s) = nl + 1
                do t = 1, nr
                    if (hi(t) >= lo(t)) call gather_and_list(fp%kernel%four_h2, &
                        work%list_r2, work%x(s) - shift(t), shift(t), &
                        work%grid%periodic_x, s, lo(t), hi(t), work%x, &
                        work%z, kinds, b%jb, b%dxb, b%dzb, b%rr2b, nbat, &
                        ch%pl_j, ch%pl_sx, nl)
                end do
                work%pl_end(s) = nl
                ch%npl = nl
                if (list_mode == 3) return
            else
                do t = 1, nr
                    if (hi(t) >= lo(t)) call gather_neighbours(fp%kernel%four_h2, &
                        work%x(s) - shift(t), s, lo(t), hi(t), work%x, work%z, &
                        kinds, b%jb, b%dxb, b%dzb, b%rr2b, nbat)
                end do
            end if
        end if
        if (fp%bc == BC_REPULSIVE) then
            call split_walls(s, work%fl, b%jb, b%dxb, b%dzb, &
                             b%rr2b, nbat, b%jw, b%dxw, b%dzw, &
                             nwall)
            if (nwall > 0) call repulsive_terms(work, b, fp, s, nwall, wall, &
                                                visc_dt)
        end if
        if (nbat == 0) return
        call kernel_eval(fp%kernel, nbat, b%rr2b, b%wb, b%fb)
        call batch_gradients(work, b, fp, s, nbat)
        if (OPTIONAL_PHYSICS .and. fp%kgc) then
            gxj => b%gxj; gzj => b%gzj
        else
            gxj => b%gxi; gzj => b%gzi
        end if
        kind = sweep_kind(fp)
        select case (kind)
        case (SWEEP_RIEMANN, SWEEP_RIEMANN_SPS)
            ! the solver adds its own sums; acc takes the SPS stress
            acc = 0
            call riemann_pairs(work, b, fp, s, nbat, gxj, gzj, visc_dt)
            if (kind == SWEEP_RIEMANN_SPS) then
                call sps_stress_loop(s, nbat, work%u, work%w, work%m, &
                                     work%txx, work%txz, work%tzz, work%ax, &
                                     work%az, work%ate, b%jb, b%gxi, b%gzi, &
                                     gxj, gzj, acc)
                call gradient_loop(s, nbat, fp%wall_factor, work%u, work%w, &
                                   work%rho, work%m, work%fl, work%gxx, &
                                   work%gxz, work%gzx, work%gzz, b%jb, &
                                   b%gxi, b%gzi, gxj, gzj)
            end if
        case (SWEEP_SPS)
            call sps_loop(fp, s, nbat, work%u, work%w, work%rho, work%pr, &
                          work%rt, work%m, work%fl, work%txx, work%txz, &
                          work%tzz, work%ax, work%az, work%ar, work%ux, &
                          work%wx, work%ate, work%gxx, work%gxz, work%gzx, &
                          work%gzz, b%jb, b%dxb, b%dzb, b%rr2b, b%wb, b%gxi, &
                          b%gzi, gxj, gzj, acc, visc_dt)
        case (SWEEP_LAMINAR)
            call laminar_loop(fp, s, nbat, work%u, work%w, work%rho, work%pr, &
                              work%rt, work%m, work%ax, work%az, work%ar, &
                              work%ux, work%wx, work%ate, b%jb, b%dxb, b%dzb, &
                              b%rr2b, b%wb, b%gxi, b%gzi, gxj, gzj, acc, &
                              visc_dt)
        case (SWEEP_TWO_PHASE)
            acc = 0
            call tensile_loop(fp, s, nbat, work%pr, work%p, b%jb, b%wb, b%tb)
            call two_phase_loop(fp, s, nbat, work%u, work%w, work%rho, &
                                work%irho, work%p, work%m, work%fl, work%ph, &
                                work%rref, work%sed, work%nuw, work%eta, &
                                work%conc, work%ax, work%az, work%ar, &
                                work%ux, work%wx, work%ate, work%cw, &
                                work%cd, work%gxx, work%gxz, work%gzx, &
                                work%gzz, b%jb, b%dxb, b%dzb, b%rr2b, b%wb, &
                                b%fb, b%tb, acc, visc_dt)
            if (fp%viscous_implicit) call multiphase_pairs(work, b, ch, s, nbat)
        case (SWEEP_GRANULAR)
            acc = 0
            call tensile_loop(fp, s, nbat, work%pr, work%p, b%jb, b%wb, b%tb)
            call granular_loop(fp, s, nbat, work%u, work%w, work%rho, &
                               work%pr, work%m, work%fl, work%bxx, work%bxz, &
                               work%bzx, work%bzz, work%ax, work%az, &
                               work%ar, work%ux, work%wx, work%ate, &
                               work%gxx, work%gxz, work%gzx, work%gzz, b%jb, &
                               b%dxb, b%dzb, b%rr2b, b%wb, b%fb, b%tb, acc, &
                               visc_dt)
            if (fp%viscous_implicit) then
                call granular_pairs(work, b, ch, fp, s, nbat)
            else
                call granular_viscous_loop(s, nbat, fp, work%u, work%w, &
                                           work%rho, work%m, work%fl, &
                                           work%eta, work%p, work%gam, &
                                           work%ax, work%az, work%ate, b%jb, &
                                           b%rr2b, b%fb, acc)
            end if
        case default
            ! (rt is read only with a tensile kernel, and allocated only then)
            rt => work%pr
            if (fp%kernel%tensile) rt => work%rt
            call water_loop(fp, s, nbat, work%u, work%w, work%rho, work%pr, &
                            rt, work%m, work%cs, work%ax, work%az, &
                            work%ar, work%ux, work%wx, work%ate, b%jb, &
                            b%dxb, b%dzb, b%rr2b, b%wb, b%gxi, &
                            b%gzi, gxj, gzj, acc, visc_dt)
        end select
        ! the sums only some scenes ask for, in arrays only they allocate
        if (OPTIONAL_PHYSICS .and. fp%water_diffusion) then
            call water_diffusion_loop(fp, s, nbat, work%rho, work%m, work%fl, &
                                      work%ar, b%jb, b%dzb, b%rr2b, b%fb, &
                                      acc(3))
        end if
        if (OPTIONAL_PHYSICS .and. vort) then
            call vorticity_loop(s, nbat, work%u, work%w, work%rho, work%m, &
                                work%fl, work%vt, b%jb, b%gxi, b%gzi, gxj, &
                                gzj)
        end if
        if (OPTIONAL_PHYSICS .and. fp%kernel_sums) then
            call kernel_sum_loop(s, nbat, work%rho, work%m, work%fl, work%sw, &
                                 b%jb, b%wb)
        end if
        work%ax(s) = work%ax(s) + acc(1)
        work%az(s) = work%az(s) + acc(2)
        work%ar(s) = work%ar(s) + acc(3)
        work%ux(s) = work%ux(s) + acc(4)
        work%wx(s) = work%wx(s) + acc(5)
        work%ate(s) = work%ate(s) + acc(6)
    end subroutine sweep_particle

    !> The batch's kernel gradients: F r_ij for both sides, or with the
    !> kernel gradient correction L_s F r_ij (i side) and L_j F r_ij (j side).
    subroutine batch_gradients(work, b, fp, s, nbat)
        type(sweep_work_t), intent(in) :: work
        type(batch_t), intent(inout) :: b
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        integer(ip) :: k, j
        real(wp) :: fx, fz
        if (.not. (OPTIONAL_PHYSICS .and. fp%kgc)) then
            !$omp simd
            do k = 1, nbat
                b%gxi(k) = b%fb(k) * b%dxb(k)
                b%gzi(k) = b%fb(k) * b%dzb(k)
            end do
            return
        end if
        associate (lm => work%lm)
            do k = 1, nbat
                j = b%jb(k)
                fx = b%fb(k) * b%dxb(k)
                fz = b%fb(k) * b%dzb(k)
                b%gxi(k) = lm(1, s) * fx + lm(2, s) * fz
                b%gzi(k) = lm(3, s) * fx + lm(4, s) * fz
                b%gxj(k) = lm(1, j) * fx + lm(2, j) * fz
                b%gzj(k) = lm(3, j) * fx + lm(4, j) * fz
            end do
        end associate
    end subroutine batch_gradients

    !> Kernel gradient correction (SPHysics' KGC, Bonet & Lok 1999): the
    !> matrix M_i = -sum_j V_j grad_i W_ij (x) r_ij over all pairs but
    !> boundary-boundary ones, symmetrised, and its inverse L_i for fluid
    !> particles where M is well conditioned (|det M| > 0.01, |M_11|,
    !> |M_22| > 0.25, the original's test); L = 1 elsewhere.  V_j = m_j /
    !> rho_j (the original keeps the initial volumes unless a filter runs).
    subroutine kgc_matrices(work, b, fp)
        type(sweep_work_t), intent(inout) :: work
        type(batch_t), intent(inout) :: b   !< scratch
        type(force_params_t), intent(in) :: fp
        integer(ip) :: lo(MAX_RANGES), hi(MAX_RANGES), t, nr, nbat, s, k, j, n
        real(wp) :: shift(MAX_RANGES), m11, m12, m21, m22, fx, fz, vi, vj, det
        real(wp), allocatable :: mm(:, :)
        n = work%grid%n
        if (.not. allocated(work%lm)) allocate (work%lm(4, size(work%x)))
        allocate (mm(4, n), source=0.0_wp)
        do s = 1, n
            call grid_ranges(work%grid, s, lo, hi, shift, nr)
            nbat = 0
            do t = 1, nr
                if (hi(t) >= lo(t)) call gather_neighbours(fp%kernel%four_h2, &
                    work%x(s) - shift(t), s, lo(t), hi(t), work%x, work%z, &
                    work%fl, b%jb, b%dxb, b%dzb, b%rr2b, nbat)
            end do
            if (nbat == 0) cycle
            call kernel_eval(fp%kernel, nbat, b%rr2b, b%wb, b%fb)
            vi = work%m(s) / work%rho(s)
            m11 = 0; m12 = 0; m21 = 0; m22 = 0
            do k = 1, nbat
                j = b%jb(k)
                vj = work%m(j) / work%rho(j)
                fx = b%fb(k) * b%dxb(k)
                fz = b%fb(k) * b%dzb(k)
                m11 = m11 - vj * fx * b%dxb(k)
                m12 = m12 - vj * fx * b%dzb(k)
                m21 = m21 - vj * fz * b%dxb(k)
                m22 = m22 - vj * fz * b%dzb(k)
                mm(:, j) = mm(:, j) - vi * [fx * b%dxb(k), fx * b%dzb(k), &
                                            fz * b%dxb(k), fz * b%dzb(k)]
            end do
            mm(:, s) = mm(:, s) + [m11, m12, m21, m22]
        end do
        do s = 1, n
            work%lm(:, s) = [1.0_wp, 0.0_wp, 0.0_wp, 1.0_wp]
            if (work%fl(s) < 0.5_wp) cycle
            m12 = 0.5_wp * (mm(2, s) + mm(3, s))
            det = mm(1, s) * mm(4, s) - m12 * m12
            if (abs(det) > 0.01_wp .and. abs(mm(1, s)) > 0.25_wp .and. &
                abs(mm(4, s)) > 0.25_wp) then
                work%lm(:, s) = [mm(4, s), -m12, -m12, mm(1, s)] / det
            end if
        end do
    end subroutine kgc_matrices


    !> The Riemann solver's terms of sorted particle s and its batch; they
    !> replace `water_loop` and the laminar viscosity (`riemann`).
    subroutine riemann_pairs(work, b, fp, s, nbat, gxj, gzj, visc_dt)
        type(sweep_work_t), intent(inout) :: work
        type(batch_t), intent(inout) :: b
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        real(wp), intent(in) :: gxj(*), gzj(*)   !< j side's kernel gradients
        real(wp), intent(inout) :: visc_dt
        real(wp) :: acc(6), acc_v, gs_i(NSLOPE)
        acc = 0; acc_v = 0; gs_i = 0
        if (fp%rs%solver == RIEMANN_VILA) then
            call vila_terms(fp%rs, fp%nu, fp%eta2, s, nbat, work%u, work%w, &
                            work%rho, work%en, work%vol, work%m, work%sl, &
                            work%gs, work%ax, work%az, work%ar, work%av, &
                            work%ate, work%ux, work%wx, b%jb, b%dxb, &
                            b%dzb, b%rr2b, b%wb, b%gxi, b%gzi, &
                            gxj, gzj, acc, acc_v, gs_i, visc_dt, b%rbuf)
            work%av(s) = work%av(s) + acc_v
        else
            call parshikov_terms(fp%rs, fp%nu, fp%eta2, s, nbat, work%u, work%w, &
                                 work%rho, work%en, work%vol, work%m, work%sl, &
                                 work%gs, work%ax, work%az, work%ar, work%ate, &
                                 work%ux, work%wx, b%jb, b%dxb, b%dzb, &
                                 b%rr2b, b%wb, b%gxi, b%gzi, gxj, &
                                 gzj, acc, gs_i, visc_dt)
        end if
        work%ax(s) = work%ax(s) + acc(1)
        work%az(s) = work%az(s) + acc(2)
        work%ar(s) = work%ar(s) + acc(3)
        work%ux(s) = work%ux(s) + acc(4)
        work%wx(s) = work%wx(s) + acc(5)
        work%ate(s) = work%ate(s) + acc(6)
        if (fp%rs%tvd) work%gs(:, s) = work%gs(:, s) + gs_i
    end subroutine riemann_pairs

    !> Whether the pair list of the last evaluation still holds every pair
    !> within 2h: the same particles in the sweep, none moved by half the
    !> skin since it was made.
    logical function list_still_valid(work, pt) result(ok)
        type(sweep_work_t), intent(in) :: work
        type(particles_t), intent(in) :: pt
        integer(ip) :: s, i, n, far, in_sweep
        real(wp) :: dx, dz
        ok = .false.
        n = work%grid%n
        if (work%nl /= n) return
        in_sweep = 0
        !$omp parallel do schedule(static) reduction(+:in_sweep)
        do i = 1, pt%np
            if (pt%iflag(i) /= 0) in_sweep = in_sweep + 1
        end do
        if (in_sweep /= n) return
        ! (a NaN position counts as moved: the grid then reports it)
        far = 0
        !$omp parallel do schedule(static) private(i, dx, dz) &
        !$omp& reduction(+:far)
        do s = 1, n
            i = work%grid%order(s)
            dx = pt%x(i) - work%xl(s)
            dz = pt%z(i) - work%zl(s)
            far = far + merge(0_ip, 1_ip, dx * dx + dz * dz < work%list_move2)
        end do
        ok = far == 0
    end function list_still_valid

    !> The kind of sweep (SWEEP_*) that runs: the scene's, or water in the
    !> water-only build, where the compiler drops the other loops.
    pure integer(ip) function sweep_kind(fp) result(kind)
        type(force_params_t), intent(in) :: fp
        kind = fp%kind
        if (.not. OPTIONAL_PHYSICS) kind = SWEEP_WATER
    end function sweep_kind

    !> Whether this scene's sweep keeps a pair list between evaluations
    !> (`compute_rates`).
    pure logical function pair_list_kept(fp, work)
        type(force_params_t), intent(in) :: fp
        type(sweep_work_t), intent(in) :: work
        pair_list_kept = .not. fp%kgc
    end function pair_list_kept

    !> Which sorted particles pair (`gather_neighbours`): with dynamic
    !> boundaries and floating bodies, work%el (1 for all but the fixed
    !> boundary particles, the first nbf), which moving boundary particles
    !> pair with every boundary particle by; else work%fl alone.
    subroutine pairing_kinds(work, fp, nbf)
        type(sweep_work_t), intent(inout) :: work
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: nbf
        integer(ip) :: s
        if (.not. (fp%floating .and. fp%bc /= BC_REPULSIVE)) return
        if (.not. allocated(work%el)) allocate (work%el(size(work%x)))
        do s = 1, work%grid%n
            work%el(s) = merge(1.0_wp, 0.0_wp, work%grid%order(s) > nbf)
        end do
    end subroutine pairing_kinds

    !> The positions the pair list was made at, by particle (x then z;
    !> zero for a particle out of the sweep), for a checkpoint.
    pure subroutine pair_list_positions(work, np, at)
        type(sweep_work_t), intent(in) :: work
        integer(ip), intent(in) :: np
        real(wp), intent(out) :: at(2 * np)
        integer(ip) :: s, i
        at = 0
        if (.not. work%list_ok) return
        do s = 1, work%nl
            i = work%grid%order(s)
            at(i) = work%xl(s)
            at(np + i) = work%zl(s)
        end do
    end subroutine pair_list_positions

    !> The pair list an evaluation made with the particles at positions
    !> `at` (`pair_list_positions`) and the sweep's particles those of
    !> pt%iflag: the same cells, chunks and lists, for a restart to go on
    !> as the run that wrote the checkpoint did.
    subroutine remake_pair_list(pt, fp, work, at, stat, errmsg)
        type(particles_t), intent(in) :: pt
        type(force_params_t), intent(in) :: fp
        type(sweep_work_t), intent(inout) :: work
        real(wp), intent(in) :: at(:)
        integer(ip), intent(out) :: stat
        character(len=*), intent(inout) :: errmsg
        integer(ip) :: s, i, n, c, np
        real(wp) :: visc_dt
        np = pt%np
        work%list_ok = .false.
        call grid_build(work%grid, at(1:np), at(np + 1:2 * np), pt%iflag, &
                        2 * fp%kernel%h, stat, errmsg)
        if (stat /= SPH_OK) return
        n = work%grid%n
        call ensure_work(work, np, fp%sps, fp%gradients, fp%granular)
        do s = 1, n
            i = work%grid%order(s)
            work%x(s) = at(i)
            work%z(s) = at(np + i)
            work%fl(s) = merge(1.0_wp, 0.0_wp, i > pt%nb)
        end do
        call pairing_kinds(work, fp, pt%nbf)
        call ensure_batches(work, fp)
        call plan_chunks(work)
        call list_begin(work, fp)
        visc_dt = 0
        ! each chunk's list as the sweep makes it (`compute_rates`)
        do c = 1, work%nchunk
            call sweep_chunk(work, work%bt(1), c, fp, visc_dt, .false., 3_ip)
        end do
        call list_end(work, n)
    end subroutine remake_pair_list

    !> Start a pair list for the n sorted particles of this sweep.
    subroutine list_begin(work, fp)
        type(sweep_work_t), intent(inout) :: work
        type(force_params_t), intent(in) :: fp
        real(wp) :: skin
        if (.not. allocated(work%pl_start)) then
            allocate (work%pl_start(size(work%x)), work%pl_end(size(work%x)), &
                      work%xl(size(work%x)), work%zl(size(work%x)))
        end if
        skin = LIST_SKIN * 2 * fp%kernel%h
        work%list_r2 = (2 * fp%kernel%h + skin)**2
        work%list_move2 = (0.5_wp * skin)**2
    end subroutine list_begin

    !> The list just made, for the n sorted particles at their present
    !> positions, serves the evaluations that follow (`list_still_valid`).
    subroutine list_end(work, n)
        type(sweep_work_t), intent(inout) :: work
        integer(ip), intent(in) :: n
        work%xl(1:n) = work%x(1:n)
        work%zl(1:n) = work%z(1:n)
        work%nl = n
        work%list_ok = .true.
    end subroutine list_end

    !> Room in a chunk's pair list for m more entries (and their shifts,
    !> on a periodic grid).
    subroutine list_reserve(ch, m, periodic)
        type(chunk_t), intent(inout) :: ch
        integer(ip), intent(in) :: m
        logical, intent(in) :: periodic
        integer(ip), allocatable :: tmp(:)
        real(wp), allocatable :: tmps(:)
        if (.not. allocated(ch%pl_j)) then
            allocate (ch%pl_j(max(16 * ch%np, m, 1024)))
        end if
        if (ch%npl + m > size(ch%pl_j)) then
            allocate (tmp(max(2 * size(ch%pl_j), ch%npl + m)))
            tmp(1:ch%npl) = ch%pl_j(1:ch%npl)
            call move_alloc(tmp, ch%pl_j)
        end if
        ! (one unused entry when the grid is not periodic)
        if (.not. allocated(ch%pl_sx)) allocate (ch%pl_sx(1))
        if (periodic .and. size(ch%pl_sx) < size(ch%pl_j)) then
            allocate (tmps(size(ch%pl_j)))
            tmps(1:ch%npl) = ch%pl_sx(1:ch%npl)
            call move_alloc(tmps, ch%pl_sx)
        end if
    end subroutine list_reserve

    !> `gather_neighbours` that also appends to the pair list pl_j (nl
    !> entries so far) the candidates within sqrt(list_r2), and on a
    !> periodic grid their range's shift to pl_sx.  (xi: the x of particle
    !> s less the shift of the range.)
    pure subroutine gather_and_list(four_h2, list_r2, xi, shift, periodic, &
                                    s, lo, hi, x, z, fl, jb, dxb, dzb, rr2b, &
                                    nbat, pl_j, pl_sx, nl)
        real(wp), intent(in) :: four_h2, list_r2, xi, shift
        logical, intent(in) :: periodic
        integer(ip), intent(in) :: s, lo, hi
        real(wp), intent(in) :: x(*), z(*), fl(*)
        integer(ip), intent(inout) :: jb(*), pl_j(*)
        real(wp), intent(inout) :: dxb(*), dzb(*), rr2b(*), pl_sx(*)
        integer(ip), intent(inout) :: nbat, nl
        integer(ip) :: j, pairs
        real(wp) :: zi, fi, drx, drz, rr2
        zi = z(s); fi = fl(s)
        do j = lo, hi
            drx = xi - x(j)
            drz = zi - z(j)
            rr2 = drx * drx + drz * drz
            jb(nbat + 1) = j
            dxb(nbat + 1) = drx
            dzb(nbat + 1) = drz
            rr2b(nbat + 1) = rr2
            pl_j(nl + 1) = j
            if (periodic) pl_sx(nl + 1) = shift
            pairs = merge(1_ip, 0_ip, fi + fl(j) > 0)
            nbat = nbat + merge(1_ip, 0_ip, rr2 < four_h2) &
                   * merge(1_ip, 0_ip, rr2 > 1.0e-18_wp) * pairs
            nl = nl + merge(1_ip, 0_ip, rr2 < list_r2) * pairs
        end do
    end subroutine gather_and_list

    !> The batch of sorted particle s from its pair-list entries a..b:
    !> those within 2h and not coincident (the list holds only kinds that
    !> pair).  On a periodic grid x(s) less each entry's shift, as the grid's
    !> search forms it (`gather_neighbours`): the same bits.
    pure subroutine gather_list(four_h2, s, a, b, pl_j, pl_sx, periodic, x, &
                                z, jb, dxb, dzb, rr2b, nbat)
        real(wp), intent(in) :: four_h2
        integer(ip), intent(in) :: s, a, b
        integer(ip), intent(in) :: pl_j(*)
        real(wp), intent(in) :: pl_sx(*)
        logical, intent(in) :: periodic
        real(wp), intent(in) :: x(*), z(*)
        integer(ip), intent(inout) :: jb(*)
        real(wp), intent(inout) :: dxb(*), dzb(*), rr2b(*)
        integer(ip), intent(inout) :: nbat
        integer(ip) :: k, j
        real(wp) :: xi, zi, drx, drz, rr2
        xi = x(s); zi = z(s)
        do k = a, b
            j = pl_j(k)
            if (periodic) then
                drx = (xi - pl_sx(k)) - x(j)
            else
                drx = xi - x(j)
            end if
            drz = zi - z(j)
            rr2 = drx * drx + drz * drz
            jb(nbat + 1) = j
            dxb(nbat + 1) = drx
            dzb(nbat + 1) = drz
            rr2b(nbat + 1) = rr2
            nbat = nbat + merge(1_ip, 0_ip, rr2 < four_h2) &
                   * merge(1_ip, 0_ip, rr2 > 1.0e-18_wp)
        end do
    end subroutine gather_list
    !> Append the neighbours of sorted particle s among candidates lo..hi
    !> to the batch: within 2h, not coincident, not boundary-boundary.
    !> (xi: the x of particle s, less the shift of the range.)
    pure subroutine gather_neighbours(four_h2, xi, s, lo, hi, x, z, fl, jb, &
                                      dxb, dzb, rr2b, nbat)
        real(wp), intent(in) :: four_h2, xi
        integer(ip), intent(in) :: s, lo, hi
        real(wp), intent(in) :: x(*), z(*), fl(*)
        integer(ip), intent(inout) :: jb(*)
        real(wp), intent(inout) :: dxb(*), dzb(*), rr2b(*)
        integer(ip), intent(inout) :: nbat
        integer(ip) :: j
        real(wp) :: zi, fi, drx, drz, rr2
        zi = z(s); fi = fl(s)
        do j = lo, hi
            drx = xi - x(j)
            drz = zi - z(j)
            rr2 = drx * drx + drz * drz
            ! store always, advance only on a neighbour: no branch
            jb(nbat + 1) = j
            dxb(nbat + 1) = drx
            dzb(nbat + 1) = drz
            rr2b(nbat + 1) = rr2
            ! a product of merges, not .and.: no unpredictable branches
            nbat = nbat + merge(1_ip, 0_ip, rr2 < four_h2) &
                   * merge(1_ip, 0_ip, rr2 > 1.0e-18_wp) &
                   * merge(1_ip, 0_ip, fi + fl(j) > 0)
        end do
    end subroutine gather_neighbours

    !> Move the fluid-boundary pairs of the batch to the wall list jw (for
    !> repulsive boundaries), keeping the order of the fluid-fluid pairs.
    !> (One compaction of the candidates and this pass over the few
    !> neighbours: the candidates' loop stored both lists, 7 stores per
    !> candidate, for 0.7 wall pairs per particle.)
    pure subroutine split_walls(s, fl, jb, dxb, dzb, rr2b, nbat, jw, dxw, &
                                dzw, nwall)
        integer(ip), intent(in) :: s
        real(wp), intent(in) :: fl(*)
        integer(ip), intent(inout) :: jb(*), jw(*)
        real(wp), intent(inout) :: dxb(*), dzb(*), rr2b(*), dxw(*), dzw(*)
        integer(ip), intent(inout) :: nbat, nwall
        integer(ip) :: k, j, n
        real(wp) :: fi
        fi = fl(s)
        n = 0
        do k = 1, nbat
            j = jb(k)
            if (fi + fl(j) > 1.5_wp) then
                n = n + 1
                jb(n) = j
                dxb(n) = dxb(k)
                dzb(n) = dzb(k)
                rr2b(n) = rr2b(k)
            else
                nwall = nwall + 1
                jw(nwall) = j
                dxw(nwall) = dxb(k)
                dzw(nwall) = dzb(k)
            end if
        end do
        nbat = n
    end subroutine split_walls








    !> Room in a chunk's implicit pairs for `nbat` more.
    subroutine reserve_pairs(ch, nbat)
        type(chunk_t), intent(inout) :: ch
        integer(ip), intent(in) :: nbat
        integer(ip) :: n0
        integer(ip), allocatable :: itmp(:)
        real(wp), allocatable :: rtmp(:)
        if (.not. allocated(ch%vpi)) allocate (ch%vpi(0), ch%vpj(0), ch%vpk(0))
        if (ch%npair + nbat <= size(ch%vpi)) return
        n0 = max(2 * size(ch%vpi), ch%npair + nbat, 1024)
        allocate (itmp(n0)); itmp(1:ch%npair) = ch%vpi(1:ch%npair)
        call move_alloc(itmp, ch%vpi)
        allocate (itmp(n0)); itmp(1:ch%npair) = ch%vpj(1:ch%npair)
        call move_alloc(itmp, ch%vpj)
        allocate (rtmp(n0)); rtmp(1:ch%npair) = ch%vpk(1:ch%npair)
        call move_alloc(rtmp, ch%vpk)
    end subroutine reserve_pairs

    !> The implicit form of the viscous part of `two_phase_loop` (the
    !> harmonic-mean and Owen viscosities, no-slip walls included): the
    !> implicit share of its pair factors lam (in the batch's tb; nonzero for
    !> the pairs that touch the sediment) as coefficients kappa = -m_i m_j lam
    !> >= 0 for `implicit_viscous_step`.  The water's other pairs (half of
    !> the movable bed's) never make a particle stiff and stay explicit.
    subroutine multiphase_pairs(work, b, ch, s, nbat)
        type(sweep_work_t), intent(inout) :: work
        type(batch_t), intent(in) :: b
        type(chunk_t), intent(inout) :: ch
        integer(ip), intent(in) :: s, nbat
        integer(ip) :: k, j, n0, n
        call reserve_pairs(ch, nbat)
        n0 = ch%npair
        n = n0
        do k = 1, nbat
            j = b%jb(k)
            ! written always, kept only with a share: no branch
            ch%vpi(n + 1) = s
            ch%vpj(n + 1) = j
            ch%vpk(n + 1) = -work%m(s) * work%m(j) * b%tb(k)
            n = n + merge(1_ip, 0_ip, b%tb(k) /= 0)
        end do
        call add_kappa_sums(s, n - n0, ch%vpj(n0 + 1:), ch%vpk(n0 + 1:), &
                            work%iv%dsum)
        ch%npair = n
    end subroutine multiphase_pairs

    !> A batch's kappa into each side's sum (`implicit_viscous_step`'s
    !> stiffness test), while the batch is at hand.
    pure subroutine add_kappa_sums(s, nbat, jb, kap, dsum)
        integer(ip), intent(in) :: s, nbat, jb(*)
        real(wp), intent(in) :: kap(*)
        real(wp), intent(inout) :: dsum(*)
        integer(ip) :: k
        real(wp) :: acc
        acc = 0
        !$omp simd reduction(+:acc)
        do k = 1, nbat
            acc = acc + kap(k)
            dsum(jb(k)) = dsum(jb(k)) + kap(k)
        end do
        dsum(s) = dsum(s) + acc
    end subroutine add_kappa_sums

    !> The implicit form of `granular_viscous_loop`: for each pair of the batch the
    !> coefficient kappa = -m_i m_j 2 eta_ij / (rho_i rho_j) r.gradW /
    !> (r^2 + eta^2) f >= 0 (f the no-slip factor of wall pairs), appended
    !> to the sweep's pair list for `implicit_viscous_step`.
    subroutine granular_pairs(work, b, ch, fp, s, nbat)
        type(sweep_work_t), intent(inout) :: work
        type(batch_t), intent(in) :: b
        type(chunk_t), intent(inout) :: ch
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nbat
        call reserve_pairs(ch, nbat)
        call granular_pair_coefficients(fp, s, nbat, b%jb, work%fl, &
                                        work%eta, work%m, work%rho, work%p, &
                                        work%gam, b%fb, b%rr2b, &
                                        ch%vpi(ch%npair + 1:), &
                                        ch%vpj(ch%npair + 1:), &
                                        ch%vpk(ch%npair + 1:))
        call add_kappa_sums(s, nbat, b%jb, ch%vpk(ch%npair + 1:), &
                            work%iv%dsum)
        ch%npair = ch%npair + nbat
    end subroutine granular_pairs



    !> Bytes of the sweep's batches (one per thread), its chunks' lists
    !> and the pair list's offsets.
    pure real(wp) function sweep_scratch_bytes(work) result(bytes)
        type(sweep_work_t), intent(in) :: work
        integer(ip) :: t, c
        bytes = 0
        if (allocated(work%bt)) then
            do t = 1, size(work%bt)
                associate (b => work%bt(t))
                    bytes = bytes + WP_BYTES * (size(b%dxb) + size(b%dzb) &
                        + size(b%rr2b) + size(b%wb) + size(b%fb) &
                        + size(b%dxw) + size(b%dzw) + size(b%gxi) &
                        + size(b%gzi)) + 4.0_wp * (size(b%jb) + size(b%jw))
                    if (allocated(b%tb)) bytes = bytes + WP_BYTES * size(b%tb)
                    if (allocated(b%gxj)) bytes = bytes + 2 * WP_BYTES * size(b%gxj)
                    if (allocated(b%rbuf)) bytes = bytes + WP_BYTES * size(b%rbuf)
                end associate
            end do
        end if
        if (allocated(work%ch)) then
            do c = 1, size(work%ch)
                associate (ch => work%ch(c))
                    if (allocated(ch%pl_j)) bytes = bytes &
                                                    + 4.0_wp * size(ch%pl_j)
                    if (allocated(ch%pl_sx)) bytes = bytes &
                                                     + WP_BYTES * size(ch%pl_sx)
                    if (allocated(ch%vpi)) bytes = bytes &
                        + (8 + WP_BYTES) * size(ch%vpi)   ! vpi, vpj, vpk
                end associate
            end do
        end if
        if (allocated(work%pl_start)) bytes = bytes + 4.0_wp &
            * (size(work%pl_start) + size(work%pl_end)) &
            + WP_BYTES * (size(work%xl) + size(work%zl))
    end function sweep_scratch_bytes

    !> Bytes `implicit_work_t` holds.
    pure real(wp) function implicit_work_bytes(iv) result(bytes)
        type(implicit_work_t), intent(in) :: iv
        bytes = 0
        if (allocated(iv%idx)) bytes = WP_BYTES * (size(iv%v0) + size(iv%dv) &
            + size(iv%dsum)) + 4.0_wp * (size(iv%idx) + size(iv%node) &
            + size(iv%fill) + size(iv%fill_up) + size(iv%fluid))
        bytes = bytes + system_bytes(iv%sys)
    end function implicit_work_bytes

    !> `implicit_work_t` for n sorted particles.
    subroutine implicit_reserve(iv, n)
        type(implicit_work_t), intent(inout) :: iv
        integer(ip), intent(in) :: n
        if (allocated(iv%idx)) then
            if (size(iv%idx) == n) return
            deallocate (iv%v0, iv%dv, iv%dsum, iv%idx, iv%node, iv%fill, &
                        iv%fill_up, iv%fluid)
        end if
        allocate (iv%v0(2, n), iv%dv(2, n), iv%dsum(n), iv%idx(n), iv%node(n), &
                  iv%fill(n), iv%fill_up(n), iv%fluid(n))
    end subroutine implicit_reserve












    !> Repulsive boundary force on the fluid particle of each fluid-boundary
    !> pair, and the wall viscosity (SPHysics guide eq. 2.12-2.16).
    !>
    !> f = n R(psi) P(xi) eps(z, u_n): R = A (1 - q)/sqrt(q) with
    !> q = psi / 2h, psi the distance along the boundary normal; P a cosine
    !> weight along the wall over the spacing to the neighbouring boundary
    !> particle; A = 0.01 c^2 / beta^2 / h (less c u_n / beta / h when the
    !> particle moves away); eps a depth and approach-speed factor.  The
    !> force is an acceleration, as in the original; in Vila's conservative
    !> form it enters as rho_a times that, and (as the original's Vila build)
    !> without the wall viscosity (`config` zeroes it).
    subroutine repulsive_terms(work, bat, fp, s, nwall, wall, visc_dt)
        type(sweep_work_t), intent(inout) :: work
        type(batch_t), intent(in) :: bat   !< its fluid-boundary pairs
        type(force_params_t), intent(in) :: fp
        integer(ip), intent(in) :: s, nwall
        type(wall_t), intent(in) :: wall
        real(wp), intent(inout) :: visc_dt
        integer(ip) :: k, j, a, b, ib
        real(wp) :: drx, drz, dux, duz, rr2, psi, xpp, delta, q, un, app, &
                    eps_z, eps_dyn, dyn_head, fac, temp, wk(1), fk(1), scale, rgw, &
                    pi_ = 3.141592653589793238_wp
        do k = 1, nwall
            j = bat%jw(k)
            ! a: the fluid particle, b: the boundary particle
            ! (the stored separation is r_s - r_j, periodic shift included)
            if (work%fl(s) > 0) then
                a = s; b = j
                drx = bat%dxw(k); drz = bat%dzw(k)
            else
                a = j; b = s
                drx = -bat%dxw(k); drz = -bat%dzw(k)
            end if
            ib = work%grid%order(b)
            ! Vila's form sums momentum rates per volume: rho_a times the
            ! acceleration
            scale = 1
            if (fp%rs%solver == RIEMANN_VILA) scale = work%rho(a)
            dux = work%u(a) - work%u(b)
            duz = work%w(a) - work%w(b)
            rr2 = drx * drx + drz * drz
            visc_dt = max(visc_dt, (drx * dux + drz * duz) / (rr2 + fp%eta2))
            psi = drx * wall%xn(ib) + drz * wall%zn(ib)
            xpp = (drx - psi * wall%xn(ib)) * wall%xt(ib) &
                  + (drz - psi * wall%zn(ib)) * wall%zt(ib)
            delta = merge(wall%delta_fwd(ib), wall%delta_back(ib), xpp > 0)
            q = psi / (2 * fp%kernel%h)
            if (q < 1 .and. psi > 0 .and. abs(xpp) < delta) then
                un = dux * wall%xn(ib) + duz * wall%zn(ib)
                app = 0.01_wp * work%cs(a)**2 * fp%inv_beta**2 / fp%kernel%h
                if (un > 0) app = app - work%cs(a) * un * fp%inv_beta &
                                  / fp%kernel%h
                eps_z = abs(1 - work%z(b) / fp%h_swl)
                dyn_head = (work%u(b)**2 + work%w(b)**2) &
                           / (2 * fp%gravity * fp%h_swl)
                if (eps_z > 1 - 0.02_wp) then
                    eps_z = 1
                else if (work%z(a) > fp%h_swl) then
                    eps_z = 0.02_wp + dyn_head
                else
                    eps_z = 0.02_wp + eps_z + dyn_head
                end if
                eps_dyn = 0
                if (un <= 0) eps_dyn = min(40 * abs(un) / fp%c0, 1.0_wp)
                fac = 0.5_wp * (1 + cos(pi_ * abs(xpp) / delta)) &
                      * app * (eps_z + eps_dyn) * (1 - q) / sqrt(q) &
                      * fp%repulsion_scale
                if (fp%floating) then   ! the reaction on the wall (a force)
                    work%ax(b) = work%ax(b) - work%m(a) * wall%xn(ib) * fac
                    work%az(b) = work%az(b) - work%m(a) * wall%zn(ib) * fac
                end if
                fac = fac * scale
                work%ax(a) = work%ax(a) + wall%xn(ib) * fac
                work%az(a) = work%az(a) + wall%zn(ib) * fac
            end if
            ! wall viscosity V_a visc_wall r.gradW / (r^2 + eta^2) u_ab
            if (fp%wall_visc == 0) cycle
            call kernel_eval(fp%kernel, 1_ip, [rr2], wk, fk)
            rgw = fk(1) * rr2
            if (fp%kgc) rgw = fk(1) * (drx * (work%lm(1, a) * drx &
                + work%lm(2, a) * drz) + drz * (work%lm(3, a) * drx &
                + work%lm(4, a) * drz))
            temp = work%m(a) / work%rho(a) * fp%wall_visc * rgw &
                   / (rr2 + fp%eta2)
            if (fp%floating) then
                work%ax(b) = work%ax(b) - work%m(a) * temp * dux
                work%az(b) = work%az(b) - work%m(a) * temp * duz
            end if
            temp = temp * scale
            work%ax(a) = work%ax(a) + temp * dux
            work%az(a) = work%az(a) + temp * duz
        end do
    end subroutine repulsive_terms
    include 'pair_loops.inc'
end module sweep
