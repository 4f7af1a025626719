"""Thin layer over the compiled core ``_core`` (double precision) and its
single-precision build ``_core_single``: the only place ``stat`` is read.

Every call into Fortran returns ``(..., stat, errmsg)``; :func:`check` turns a
non-zero status into :class:`SPHError` (or :class:`SPHBlowUp` for a runtime
guard) with the core's message.  Arrays are cast once to the dtype and layout
the core expects, so that f2py never copies them behind our back.
"""

from __future__ import annotations

import numpy as np

from .thread_policy import configure_openmp_environment

configure_openmp_environment()   # read by the OpenMP runtime as it loads
from . import _core  # noqa: E402

_api = _core.api

#: The option ``precision``'s codes: 1 single, 2 double (the default).
SINGLE, DOUBLE = 1, 2


#: The APIs of the cores loaded so far, by precision (`_api_of`).
_apis = {DOUBLE: _api}


def _api_of(precision: int):
    """The API of the core built for ``precision``: ``_core`` computes in
    double, ``_core_single`` (loaded on first use) in single precision."""
    if precision not in _apis:
        if precision != SINGLE:
            raise ValueError(f"precision must be 1 (single) or 2 (double), "
                             f"not {precision!r}")
        from . import _core_single
        api = _core_single.api
        n, _ = _api.get_threads()      # the threads are the process's
        check(*api.set_threads(int(n)))
        _apis[SINGLE] = api
    return _apis[precision]

#: Columns of the state array exchanged with the core (fortran/core/particles.f90).
FIELDS = ("x", "z", "u", "w", "rho", "p", "mass", "te")

#: Status codes (fortran/core/status.f90).
SPH_OK, SPH_VALUE_ERROR, SPH_STATE_ERROR, SPH_BLOWUP, SPH_LIMIT = range(5)

#: Events returned by ``advance`` (fortran/schemes/run_loop.f90).
EV_PART, EV_DETAIL, EV_DONE, EV_PAUSE, EV_FLUSH = range(1, 6)

#: Checkpoint entry flags and sizes (fortran/io/checkpoint.f90).
CK_INTEGER, CK_RESIZABLE, CK_ABSENT, CK_END = 1, 2, -1, -2



def _clock_fields() -> tuple[str, ...]:
    names = (_api.clock_name(k) for k in range(1, int(_api.clock_size()) + 1))
    return tuple(bytes(np.asarray(n)).decode().strip() for n in names)


#: Entries of the clock, as the core names them (``CLOCK_NAMES`` in
#: fortran/schemes/simulation.f90), in the order ``get_clock`` returns them.
CLOCK_FIELDS = _clock_fields()

#: Columns of ``get_floating_bodies`` (fortran/geometry/floating_bodies.f90,
#: body_state): the body and the rates of its last move.
BODY_FIELDS = ("first", "last", "mass", "inertia", "x_size", "z_size",
               "density", "specific_weight", "friction", "x_centre",
               "z_centre", "u", "w", "omega", "udot", "wdot", "omegadot")


class SPHError(RuntimeError):
    """An error reported by the Fortran core."""


class SPHBlowUp(SPHError):
    """A runtime guard stopped the run (NaN, density, lost particles, dt)."""


class SPHLimit(SPHError):
    """A resource limit of the core: the neighbour grid would need too many
    cells (the particles spread too far for their h)."""


class RunLimitReached(SPHError):
    """The run reached a limit the user set (steps or wall time)."""


def _message(errmsg) -> str:
    if isinstance(errmsg, bytes):
        errmsg = errmsg.decode(errors="replace")
    return str(errmsg).strip()


def check(stat: int, errmsg) -> None:
    """Raise the exception that matches a core status code."""
    if stat == SPH_OK:
        return
    msg = _message(errmsg) or f"core failed with status {stat}"
    if stat == SPH_BLOWUP:
        raise SPHBlowUp(msg)
    if stat == SPH_LIMIT:
        raise SPHLimit(msg)
    raise SPHError(msg)


if _api.nfield_expected() != len(FIELDS):  # pragma: no cover - build mismatch
    raise ImportError("sphysics2d._core was built for another state layout")


class CoreHandle:
    """One simulation inside the core, freed when this object is."""

    def __init__(self, np_total: int, nb: int, nbf: int,
                 precision: int = DOUBLE):
        self._api = _api_of(precision)
        handle, stat, errmsg = self._api.create(np_total, nb, nbf)
        check(stat, errmsg)
        self.handle = int(handle)
        self.np_total, self.nb, self.nbf = np_total, nb, nbf
        self.last_energy_lines = np.zeros((0, 7))

    def __del__(self):
        handle = getattr(self, "handle", 0)
        if handle:
            self._api.destroy(handle)
            self.handle = 0

    def set_option(self, name: str, value) -> None:
        if isinstance(value, (bool, np.bool_)):
            value = int(value)
        if isinstance(value, (int, np.integer)):
            check(*self._api.set_int(self.handle, name, int(value)))
        else:
            check(*self._api.set_real(self.handle, name, float(value)))

    def add_gate(self, first: int, last: int, vx: float, vz: float,
                 t0: float) -> None:
        check(*self._api.add_gate(self.handle, first, last, vx, vz, t0))

    def set_wall_links(self, prev: np.ndarray, nxt: np.ndarray) -> None:
        check(*self._api.set_wall_links(self.handle, prev, nxt))

    def set_wall_ghosts(self, gx: np.ndarray, gz: np.ndarray) -> None:
        check(*self._api.set_wall_ghosts(self.handle,
                                         np.ascontiguousarray(gx, dtype=np.float64),
                                         np.ascontiguousarray(gz, dtype=np.float64)))

    def add_paddle(self, pd: dict) -> None:
        f = lambda key: np.ascontiguousarray(pd.get(key, [0.0]), dtype=np.float64)
        table = np.ascontiguousarray(pd.get("table", np.zeros((2, 3))), dtype=np.float64)
        check(*self._api.add_paddle(self.handle, int(pd["kind"]), int(pd["first"]),
                                    int(pd["last"]), float(pd.get("xc", 0.0)),
                                    float(pd.get("swl", 0.0)),
                                    float(pd.get("flap_length", 0.0)),
                                    float(pd.get("stroke", 0.0)), f("amp"),
                                    f("period"), f("t_start"),
                                    np.ascontiguousarray(table[:, 0]),
                                    np.ascontiguousarray(table[:, 1]),
                                    np.ascontiguousarray(table[:, 2])))

    def add_wedge(self, wg: dict) -> None:
        table = np.ascontiguousarray(wg["table"], dtype=np.float64)
        check(*self._api.add_wedge(self.handle, int(wg["first"]), int(wg["last"]),
                                   float(wg["slope"]), np.ascontiguousarray(table[:, 0]),
                                   np.ascontiguousarray(table[:, 1])))

    def add_floating_body(self, body: dict) -> None:
        """A floating body (keys of :data:`BODY_FIELDS` from ``first`` to
        ``omega``; ``x_size z_size density specific_weight`` optional)."""
        get = lambda key: float(body.get(key, 0.0))  # noqa: E731
        check(*self._api.add_floating_body(
            self.handle, int(body["first"]), int(body["last"]),
            float(body["mass"]), float(body["inertia"]), get("x_size"),
            get("z_size"), get("density"), get("specific_weight"),
            get("friction"), float(body["x_centre"]), float(body["z_centre"]),
            get("u"), get("w"), get("omega")))

    def set_floating_body(self, k: int, body: dict) -> None:
        """Restart body ``k`` (0-based) at ``x_centre z_centre`` with
        ``u w omega``, its particles where the state now puts them (after
        :meth:`initialise` and :meth:`set_state`)."""
        check(*self._api.set_floating_body(
            self.handle, int(k) + 1, float(body["x_centre"]),
            float(body["z_centre"]), float(body["u"]), float(body["w"]),
            float(body["omega"])))

    def floating_bodies(self, cap: int = 64) -> list[dict]:
        """The bodies' current state: one dict of :data:`BODY_FIELDS` each."""
        state, n, stat, errmsg = self._api.get_floating_bodies(self.handle, cap)
        check(stat, errmsg)
        out = []
        for k in range(min(int(n), cap)):
            row = dict(zip(BODY_FIELDS, state[:, k].tolist()))
            row["first"], row["last"] = int(row["first"]), int(row["last"])
            out.append(row)
        return out

    def set_phases(self, phase: np.ndarray) -> None:
        check(*self._api.set_phases(self.handle, phase))

    def set_phase_option(self, k: int, name: str, value) -> None:
        if isinstance(value, (bool, np.bool_, int, np.integer)):
            check(*self._api.set_phase_int(self.handle, k, name, int(value)))
        else:
            check(*self._api.set_phase_real(self.handle, k, name, float(value)))

    def set_backpressure(self, p_back: np.ndarray) -> None:
        check(*self._api.set_backpressure(self.handle, p_back))

    def memory(self) -> dict:
        b, stat, errmsg = self._api.memory_bytes(self.handle)
        check(stat, errmsg)
        return dict(zip(("particles", "rates", "sweep", "optional physics"),
                        (int(v) for v in b)))

    def field(self, name: str) -> np.ndarray:
        out, stat, errmsg = self._api.get_field(self.handle, name, self.np_total)
        check(stat, errmsg)
        return np.array(out)

    def set_state(self, state: np.ndarray, iflag: np.ndarray) -> None:
        check(*self._api.set_state(self.handle, state, iflag))

    def get_state(self, state: np.ndarray, iflag: np.ndarray) -> None:
        check(*self._api.get_state(self.handle, state, iflag))

    def initialise(self) -> None:
        check(*self._api.initialise(self.handle))

    def advance(self, t_until: float, max_steps: int, energy: np.ndarray):
        """Run to the next event; returns (event, energy lines due)."""
        max_steps = int(min(max_steps, 2**31 - 1))
        n_energy, event, stat, errmsg = self._api.advance(
            self.handle, float(t_until), max_steps, energy)
        lines = energy[:, :n_energy].T.copy()
        # kept so that a caller can still write the lines of a failed call
        self.last_energy_lines = lines
        check(stat, errmsg)
        return int(event), lines

    def clock(self) -> dict:
        info, stat, errmsg = self._api.get_clock(self.handle, len(CLOCK_FIELDS))
        check(stat, errmsg)
        return dict(zip(CLOCK_FIELDS, info.tolist()))

    def lost(self, cap: int = 1000):
        """Lost particles not reported before: (index, time, x, z) rows."""
        idx, t, x, z, n, stat, errmsg = self._api.get_lost(self.handle, cap)
        check(stat, errmsg)
        return [(int(idx[k]), float(t[k]), float(x[k]), float(z[k]))
                for k in range(n)]

    # -- checkpoints (fortran/io/checkpoint.f90) --
    def checkpoint_entries(self) -> list[tuple[int, str, int, int]]:
        """(k, name, n, flags) of every checkpoint entry; n < 0 for an
        entry this run does not use."""
        out, k = [], 1
        while True:
            name, n, flags, stat, errmsg = self._api.checkpoint_query(self.handle, k)
            check(stat, errmsg)
            if n == CK_END:
                return out
            out.append((k, _message(name), int(n), int(flags)))
            k += 1

    def checkpoint_get(self, k: int, n: int) -> np.ndarray:
        if n == 0:
            return np.zeros(0)
        values, stat, errmsg = self._api.checkpoint_get(self.handle, k, n)
        check(stat, errmsg)
        return np.array(values)

    def checkpoint_put(self, k: int, values: np.ndarray) -> None:
        values = np.ascontiguousarray(values, dtype=np.float64).ravel()
        check(*self._api.checkpoint_put(self.handle, k, values))

    def restart_from_output(self, itime: int, time: float, ngrab: int,
                            dt: float, ngrab_det: int) -> None:
        check(*self._api.restart_from_output(self.handle, float(itime), float(time),
                                             int(ngrab), float(dt), int(ngrab_det)))

    def energy_now(self) -> np.ndarray:
        e, stat, errmsg = self._api.energy_now(self.handle)
        check(stat, errmsg)
        return np.array(e)


#: The most threads the sweep takes (the core refuses more, too).
MAX_THREADS = 1024


def set_threads(n: int) -> None:
    """Threads the pair sweep uses from now on (the whole process).

    The results are the same to the last bit for any number: the sweep's
    chunks of cell rows or columns are fixed by the grid, not by the
    threads.  ``n`` is 1 to :data:`MAX_THREADS`.
    """
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_THREADS:
        raise ValueError(f"threads must be a whole number from 1 to "
                         f"{MAX_THREADS}, not {n!r}")
    for api in _apis.values():
        check(*api.set_threads(n))


def threads() -> tuple[int, bool]:
    """Threads the next sweep will use, and whether the core has OpenMP."""
    n, with_openmp = _api.get_threads()
    return int(n), bool(with_openmp)


def new_state(n: int) -> tuple[np.ndarray, np.ndarray]:
    """A zeroed state array in the core's layout and its iflag array."""
    return (np.zeros((n, len(FIELDS)), dtype=np.float64, order="F"),
            np.ones(n, dtype=np.int32))
