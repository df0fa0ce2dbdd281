"""The vehicle-track system: parameters, solver settings, prepared routes,
static equilibrium.

A `System` bundles what a simulation needs besides the route: the vehicle
(tcsim.vehicle.VehicleParams), the track (TrackParams), the contact table
(tcsim.contact.ContactTable, or any table with its fields) and the solver
settings (`SolverParams`). `System.prepare(route, v)` turns a route and a
speed into a `Prepared` system: the frame and geometry tables of the route,
the packed contact table and the parameter vector of the numba right-hand
side, with `rhs(t, y)` and `jacobian(t, y)` for any caller (the integrator,
the static equilibrium, the linearisation of tcsim.modal).

Every parameter is required: the values live in the parameter sets shipped
with tcsim (tcsim/params; `tcsim.load_system("hsfv1")` builds a System from
them, and the pipeline's Hydra tree selects the same files).
"""
from __future__ import annotations

import dataclasses
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np

from .constants import GRAVITY
from .contact import NCF, NS, F_GAP, F_R, OUT_DZ, contact_lookup, pack_contact, slot_offset
from .bogie import rhs as model_rhs
from .integrator import METHODS, fd_jacobian
from .state import B_Z, FR_STRIDE, TRK_Z, WS_Z, Layout, layout_of
from .track import geometry_table as _geometry_table, straight_route
from .vehicle import P_SPIN as P_SPIN_, P_TOPO, TrackParams, VehicleParams, pack_params, work_size

__all__ = ["SolverParams", "System", "Prepared", "static_equilibrium", "steady_state", "KINKS", "TREAD_CONTACT"]

KINKS = ("pointwise", "impulse")
TREAD_CONTACT = ("single", "multi")


#: quadratures of the quality-function integrals (solver.qf_rule)
QF_RULES = ("trapezoid", "parabola")


@dataclass(frozen=True)
class SolverParams:
    """Integrator and run-control settings (tcsim/params/solver/default.yaml, which
    holds every value with its unit and source).

    method: the Rosenbrock method (tcsim.integrator.METHODS: ros2, ros34pw2,
    rodas3, ros3p); qf_rule "trapezoid" | "parabola": the quadrature of the
    quality-function integrals over the steps (tcsim.integrator, window);
    step [s] nominal (largest) step; jac_every [-] accepted steps
    between Jacobian refreshes; jac_stale [-] age from which a rejected step
    refreshes the Jacobian (younger: the step is halved); atol_q [m or rad],
    atol_u [m/s or rad/s], rtol [-] tolerances of the embedded error estimate
    (R5 of tcsim.integrator); step_min [s] smallest step; grow_max [-] largest
    step growth after an accepted step; contact_smoothing [m] width over
    which the contact table's fields are averaged (tcsim.contact.pack_contact;
    0 = the table as it is); tread_contact "single" | "multi": one tread
    candidate per wheel (the rigid table's touching point) or all the
    table's tread candidates, sharing the load elastically;
    error_fast_velocities "include" | "exclude" the stiff DOFs' velocities
    (tcsim.state.FAST_DOFS) from the step control; error_fast_weight [-] their
    weight in the error norm when included; table_ds [m] grid of the
    frame/geometry tables; kinks "pointwise" | "impulse" (MODEL.md §2);
    fastsim_nx, fastsim_ny FASTSIM grid; nadal_limit [-] Y/Q beyond which a
    wheel counts as climbing; derail_time [s] how long it may last; y_derail
    [m] largest wheelset displacement relative to the rail (flange beyond);
    y_diverge [m] body or wheelset excursion from the start state (the
    static equilibrium) taken as divergence; angle_diverge [rad] the same
    for angles; newton_tol [m/s^2] residual of
    the static equilibrium; lead_in [m] how far before its leading wheelset
    reaches the TC a simulation from the static equilibrium starts
    (tcsim.simulate.start_of).
    """

    method: str
    qf_rule: str
    step: float
    jac_every: int
    jac_stale: int
    atol_q: float
    atol_u: float
    rtol: float
    step_min: float
    grow_max: float
    contact_smoothing: float
    tread_contact: str
    error_fast_velocities: str
    error_fast_weight: float
    table_ds: float
    kinks: str
    fastsim_nx: int
    fastsim_ny: int
    nadal_limit: float
    derail_time: float
    y_derail: float
    y_diverge: float
    angle_diverge: float
    newton_tol: float
    lead_in: float

    def __post_init__(self):
        for name in ("step", "atol_q", "atol_u", "rtol", "step_min", "table_ds", "nadal_limit", "derail_time",
                     "y_derail", "y_diverge", "angle_diverge", "newton_tol"):
            if not getattr(self, name) > 0:
                raise ValueError(f"solver.{name} must be > 0; got {getattr(self, name)!r}")
        if self.jac_every < 1 or self.jac_stale < 1:
            raise ValueError(f"solver.jac_every and jac_stale must be >= 1; got {self.jac_every!r}, "
                             f"{self.jac_stale!r}")
        if not self.grow_max >= 1:
            raise ValueError(f"solver.grow_max must be >= 1; got {self.grow_max!r}")
        if self.method not in METHODS:
            raise ValueError(f"solver.method must be one of {tuple(METHODS)}; got {self.method!r}")
        if self.qf_rule not in QF_RULES:
            raise ValueError(f"solver.qf_rule must be one of {QF_RULES}; got {self.qf_rule!r}")
        if self.kinks not in KINKS:
            raise ValueError(f"solver.kinks must be one of {KINKS}; got {self.kinks!r}")
        if self.tread_contact not in TREAD_CONTACT:
            raise ValueError(f"solver.tread_contact must be one of {TREAD_CONTACT}; got {self.tread_contact!r}")
        if self.error_fast_velocities not in ("include", "exclude"):
            raise ValueError(f"solver.error_fast_velocities must be 'include' or 'exclude'; "
                             f"got {self.error_fast_velocities!r}")
        if not 0 <= self.error_fast_weight <= 1:
            raise ValueError(f"solver.error_fast_weight must be in [0, 1]; got {self.error_fast_weight!r}")
        if not self.lead_in >= 0:
            raise ValueError(f"solver.lead_in must be >= 0 m; got {self.lead_in!r}")
        if self.contact_smoothing < 0:
            raise ValueError(f"solver.contact_smoothing must be >= 0 m; got {self.contact_smoothing!r}")
        if self.fastsim_nx < 1 or self.fastsim_ny < 1:
            raise ValueError("solver.fastsim_nx and fastsim_ny must be >= 1")


@dataclass(frozen=True, eq=False)
class Prepared:
    """A system prepared for one route and speed: the arrays of the numba
    right-hand side (tcsim.vehicle.accelerations).

    p parameter vector (tcsim.vehicle.pack_params); fdata, fs0 [m], fds [m]
    the route's frame table; gdata the geometry table on the same grid;
    ctab the packed contact table; r0 [m] its centred rolling radius.
    """

    p: np.ndarray
    fdata: np.ndarray
    fs0: float
    fds: float
    gdata: np.ndarray
    ctab: np.ndarray
    r0: float

    @property
    def layout(self) -> Layout:
        """The state layout (tcsim.state.TWO_AXLE or BOGIE) of this system."""
        return layout_of("bogie" if self.p[P_TOPO] > 0.5 else "two_axle")

    @property
    def arrays(self) -> tuple:
        """(p, fdata, fs0, fds, gdata, ctab): the model tuple of tcsim.integrator."""
        return (self.p, self.fdata, self.fs0, self.fds, self.gdata, self.ctab)

    def rhs(self, t: float, y: np.ndarray):
        """(dy/dt (ny,), aux (naux,), bad) at time t [s] and state y (tcsim.state); bad != 0: non-finite."""
        lay = self.layout
        f = np.zeros(lay.ny)
        aux = np.zeros(lay.naux)
        wk = np.zeros(work_size(self.p))
        y = np.asarray(y, dtype=float)
        if y.shape != (lay.ny,):
            raise ValueError(f"state must have shape ({lay.ny},) ({lay.topology}); got {y.shape}")
        bad = model_rhs(t, y, self.p, self.fdata, self.fs0, self.fds, self.gdata, self.ctab, f, aux, wk)
        return f, aux, bad

    def jacobian(self, t: float, y: np.ndarray) -> np.ndarray:
        """Forward-difference Jacobian of the accelerations, (nq, ny) (tcsim.integrator.fd_jacobian)."""
        y = np.asarray(y, dtype=float)
        lay = self.layout
        f0, _, _ = self.rhs(t, y)
        J = np.zeros((lay.nq, lay.ny))
        fd_jacobian(t, y, f0, self.arrays, J, np.zeros(lay.ny), np.zeros(lay.ny), np.zeros(lay.naux),
                    np.zeros(work_size(self.p)), False)   # fresh given: the integrator's own signature
        return J


#: the last route tables built (frame and geometry tables by route value, speed and grid): a batch that simulates
#: one route more than once (both kink readings of a map point, the robustness variants, a benchmark's runs)
#: builds them once. Keyed by the route's repr (its shape's coefficients and every length, exactly), so an equal
#: route built anew hits too; the arrays are read only by the kernels.
_TABLES: "OrderedDict[tuple, Any]" = OrderedDict()
TABLE_CACHE_SIZE = 12   # entries: a route's frame and geometry tables and its events (tcsim.simulate) per kink reading


def _route_key(route) -> str | None:
    """The route's repr as a cache key, or None where it may not identify the route's values (an object repr with
    an address, or an abbreviated array): such a route's tables are built every time."""
    r = repr(route)
    return None if (" at 0x" in r or "..." in r) else r


def _cached(key, build):
    if key[1] is None:
        return build()
    hit = _TABLES.get(key)
    if hit is None:
        hit = _TABLES[key] = build()
        while len(_TABLES) > TABLE_CACHE_SIZE:
            _TABLES.popitem(last=False)
    else:
        _TABLES.move_to_end(key)
    return hit


def route_cached(kind: str, route, key: tuple, build):
    """build(), cached in `_TABLES` under (kind, the route's value, *key) like the route's tables (built every time for
    a route whose repr does not identify it)."""
    return _cached((kind, _route_key(route)) + tuple(key), build)


def frame_table(route, v: float, ds: float, s_min: float, s_max: float):
    """route.frame_table(v, ds=ds, s_min=s_min, s_max=s_max), cached (`_TABLES`)."""
    return _cached(("frame", _route_key(route), float(v), float(ds), float(s_min), float(s_max)),
                   lambda: route.frame_table(v, ds=ds, s_min=s_min, s_max=s_max))


def geometry_table(route, s0: float, ds: float, n: int, a: float) -> np.ndarray:
    """tcsim.track.geometry_table(route, s0, ds, n, a), cached (`_TABLES`)."""
    return _cached(("geometry", _route_key(route), float(s0), float(ds), int(n), float(a)),
                   lambda: _geometry_table(route, s0, ds, n, a))


_PACKED: dict[tuple, tuple[Any, np.ndarray, float]] = {}


def _packed_contact(contact, smooth: float, tread: str):
    """(packed array, centred rolling radius r0 [m]) of a contact table,
    cached per table object, smoothing width [m] and tread model."""
    key = (id(contact), float(smooth), tread)
    hit = _PACKED.get(key)
    if hit is not None and hit[0] is contact:
        return hit[1], hit[2]
    packed = pack_contact(contact, smooth, tread)
    out = np.zeros(NCF)
    contact_lookup(packed, 0.0, out)
    rr = []
    for w in range(2):   # the touching (smallest-gap) slot of each wheel at y = 0
        g = [out[slot_offset(w, c) + F_GAP] for c in range(NS)]
        rr.append(out[slot_offset(w, int(np.argmin(g))) + F_R])
    r0 = 0.5 * (rr[0] + rr[1])
    if not (0.2 < r0 < 0.7):
        raise ValueError(f"contact table: centred rolling radius {r0!r} m is implausible (expected 0.2-0.7 m)")
    _PACKED[key] = (contact, packed, r0)
    return packed, r0


def _material(contact):
    """(mu, G, nu) of the wheel-rail pair: from the contact table's params
    (tcsim.contact.ContactParams, tcsim/params/contact) or the table's own attributes."""
    src = getattr(contact, "params", contact)
    try:
        return float(src.mu), float(src.G), float(src.nu)
    except AttributeError as e:
        raise ValueError(f"contact table must carry mu, G, nu (in .params or itself): {e}") from None


@dataclass(frozen=True, eq=False)
class System:
    """Vehicle, track, contact table and solver settings of a simulation."""

    vehicle: VehicleParams
    track: TrackParams
    contact: Any
    solver: SolverParams

    def __post_init__(self):
        for name, cls in (("vehicle", VehicleParams), ("track", TrackParams), ("solver", SolverParams)):
            if not isinstance(getattr(self, name), cls):
                raise ValueError(f"System.{name} must be a {cls.__name__}; got {type(getattr(self, name)).__name__}")

    def replace(self, **changes) -> "System":
        """A copy with some of vehicle, track, contact, solver replaced."""
        return dataclasses.replace(self, **changes)

    def with_solver(self, **changes) -> "System":
        """A copy with some solver settings changed, e.g. with_solver(kinks="impulse")."""
        return dataclasses.replace(self, solver=dataclasses.replace(self.solver, **changes))

    def packed_contact(self):
        """(packed contact table, centred rolling radius r0 [m]) under this solver's contact settings."""
        return _packed_contact(self.contact, self.solver.contact_smoothing, self.solver.tread_contact)

    def prepare(self, route, v: float, *, s_start: float = 0.0, s_max: float | None = None,
                free_wheelset: bool = False, free_load: float = 0.0, creep: bool = True) -> Prepared:
        """The system on `route` at speed v [m/s], the body frame starting at
        s_start [m]; tables cover the route up to s_max [m] (default its
        length). free_wheelset: body frozen, each wheelset loaded by a constant
        free_load [N] instead of the suspension (MODEL.md §6 checks 8, 9);
        creep False: no tangential forces."""
        if isinstance(v, bool) or not (isinstance(v, (int, float)) and v > 0):
            raise ValueError(f"speed v must be a number > 0 m/s; got {v!r}")
        ctab, r0 = self.packed_contact()
        a = self.vehicle.reach
        s_hi = (route.length if s_max is None else s_max) + a + 5.0
        ft = frame_table(route, v, self.solver.table_ds, s_start - a - 5.0, s_hi)
        n = ft.data.shape[0]
        if self.vehicle.bogie is None:
            gdata = geometry_table(route, ft.s0, ft.ds, n, a)
        else:   # the bogie frames in the body's frame, the wheelsets in their bogie's (tcsim.bogie)
            gdata = np.ascontiguousarray(np.hstack([geometry_table(route, ft.s0, ft.ds, n, self.vehicle.bogie.a_b),
                                                    geometry_table(route, ft.s0, ft.ds, n, self.vehicle.suspension.a)]))
        mu, G, nu = _material(self.contact)
        p = pack_params(self.vehicle, self.track, v=float(v), r0=r0, mu=mu, G=G, nu=nu, nx=self.solver.fastsim_nx,
                        ny=self.solver.fastsim_ny, free_wheelset=free_wheelset, free_load=free_load, creep=creep,
                        s_start=s_start)
        return Prepared(p, ft.data, ft.s0, ft.ds, gdata, ctab, r0)

    def prepare_straight(self, v: float, *, creep: bool = True, free_wheelset: bool = False,
                         free_load: float = 0.0) -> Prepared:
        """The straight-track set-up of the static equilibrium and of its
        linearisation (tcsim.modal): body frame at s = 10 m of a 40 m straight."""
        return self.prepare(straight_route(40.0), v, s_start=10.0, creep=creep, free_wheelset=free_wheelset,
                            free_load=free_load, s_max=30.0)


_EQ_CACHE: dict = {}


def _equilibrium_guess(system: System, free_wheelset: bool, free_load: float) -> np.ndarray:
    """Static deflections of the linear springs under the static loads: the Newton start."""
    veh = system.vehicle
    b, w, s_ = veh.body, veh.wheelset, veh.suspension
    lay = layout_of(veh)
    track = system.track
    g = GRAVITY
    bg = veh.bogie
    if bg is None:
        Q = (free_load / 2.0 if free_wheelset else b.mass * g / 4.0) + w.mass * g / 2.0
    else:
        Q = veh.static_wheel_load(g)
    y = np.zeros(lay.ny)
    packed, _ = system.packed_contact()
    out = np.zeros(NCF)
    contact_lookup(packed, 0.0, out)
    for k in range(lay.n_ws):
        zt = -(2 * Q + track.m_z * g) / track.k_z
        y[lay.trk(k) + TRK_Z] = zt
        # the centred wheelset on its rails (the table's rigid height) pressed in by ~0.1 mm (Hertz)
        y[lay.ws(k) + WS_Z] = zt + out[OUT_DZ] - 1e-4
    if bg is None:
        if not free_wheelset:
            y[B_Z] = -b.mass * g / (4 * s_.k_z) + y[lay.ws(0) + WS_Z]
    else:
        for f in range(2):
            zf = -(b.mass / 2.0 + bg.mass) * g / (4 * s_.k_z) + y[lay.ws(2 * f) + WS_Z]
            y[lay.ws0 - 2 * FR_STRIDE + FR_STRIDE * f + 2] = zf
        y[B_Z] = -b.mass * g / (4 * bg.k_z) + y[lay.ws0 - 2 * FR_STRIDE + 2]
    return y


def static_equilibrium(system: System, v: float = 20.0, *, creep: bool = True, free_wheelset: bool = False,
                       free_load: float = 0.0) -> np.ndarray:
    """Equilibrium positions on straight track (velocities zero but, with
    `wheelset.spin: dof`, the spin rates: those of free rolling, zero net
    torque about each axle), Newton's method on the accelerations with the
    finite-difference Jacobian.

    v [m/s] speed (spin v / r0, creepage denominators); creep False: the
    static problem without tangential forces; free_wheelset, free_load as
    `System.prepare`. Cached per inputs. Returns the state (NY,) [m, rad]
    (tcsim.state). Raises RuntimeError when Newton does not converge.
    """
    sol = system.solver
    key = (id(system.contact), system.vehicle, system.track, float(v), creep, free_wheelset, float(free_load),
           sol.fastsim_nx, sol.fastsim_ny, sol.newton_tol, sol.contact_smoothing, sol.tread_contact)
    hit = _EQ_CACHE.get(key)
    if hit is not None and hit[0] is system.contact:
        return hit[1].copy()
    prep = system.prepare_straight(v, creep=creep, free_wheelset=free_wheelset, free_load=free_load)
    y = _equilibrium_guess(system, free_wheelset, free_load)
    lay = layout_of(system.vehicle)
    nq, spin0 = lay.nq, lay.spin0
    rows = np.arange(spin0) if not free_wheelset else np.arange(lay.ws0, spin0)   # the spin angles are cyclic
    cols = rows
    if system.vehicle.wheelset.spin == "dof":
        # the spin DOF: its rate is the unknown of its torque balance (free rolling)
        rows = np.concatenate([rows, spin0 + np.arange(lay.n_ws)])
        cols = np.concatenate([cols, nq + spin0 + np.arange(lay.n_ws)])
    for _ in range(60):
        f, _, bad = prep.rhs(0.0, y)
        if bad:
            raise RuntimeError("static equilibrium: non-finite accelerations")
        r = f[nq:][rows]
        if np.max(np.abs(r)) < sol.newton_tol:
            break
        J = prep.jacobian(0.0, y)
        K = J[np.ix_(rows, cols)]
        dq = np.linalg.lstsq(K, -r, rcond=None)[0]
        # limit the step so that a contact does not open (Hertz stiffness -> 0)
        big = np.max(np.abs(dq))
        y[cols] += (min(1.0, 1e-3 / big) if big > 0 else 1.0) * dq
    else:
        raise RuntimeError(f"static equilibrium: Newton did not converge (residual {np.max(np.abs(r)):.3g} m/s^2)")
    _EQ_CACHE[key] = (system.contact, y.copy())
    return y


def steady_state(prep: Prepared, y0: np.ndarray, *, tol: float = 1e-6, iters: int = 80) -> np.ndarray:
    """The steady state of a prepared system whose frames all lie on track
    of constant curvature and cant (a long circular curve, or the straight):
    the positions and spin rates at which every acceleration vanishes, by
    Newton's method on the right-hand side at t = 0 with the finite-difference
    Jacobian, from y0 (velocities zero but the spin rates). A quasi-static
    curving computation independent of the time integration (no transition,
    no history). Returns the state; RuntimeError when Newton does not
    converge to tol [m/s^2]."""
    lay = prep.layout
    y = np.array(y0, dtype=float)
    y[lay.nq:lay.nq + lay.spin0] = 0.0
    rows = np.arange(lay.spin0)
    cols = rows
    if prep.p[P_SPIN_] > 1.5:
        rows = np.concatenate([rows, lay.spin0 + np.arange(lay.n_ws)])
        cols = np.concatenate([cols, lay.nq + lay.spin0 + np.arange(lay.n_ws)])
    r = np.inf
    for _ in range(iters):
        f, _, bad = prep.rhs(0.0, y)
        if bad:
            raise RuntimeError("steady state: non-finite accelerations")
        r = f[lay.nq:][rows]
        if np.max(np.abs(r)) < tol:
            return y
        J = prep.jacobian(0.0, y)
        dq = np.linalg.lstsq(J[np.ix_(rows, cols)], -r, rcond=None)[0]
        big = np.max(np.abs(dq))
        y[cols] += (min(1.0, 1e-3 / big) if big > 0 else 1.0) * dq
    raise RuntimeError(f"steady state: Newton did not converge (residual {np.max(np.abs(r)):.3g} m/s^2)")
