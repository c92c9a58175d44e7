"""Intelligent Hardware Units: one small neural module per sensor and per actuator.

Data layout (Téllez & Angulo 2008; docs/legged.md §1). A network is a list of modules and
a list of directed connections ``src -> dst`` (``dst`` reads ``y_src(t-1)``).
Its parameters are ONE flat float64 vector:

* modules first, in declaration order, ``PARAMS_PER_TYPE[type]`` genes each;
  for the default ``tanh`` module these are ``(w_own, w_ii, b_i)``;
* then connections, in declaration order, one weight each.

``Network.slices`` names every block (module name, or ``"src->dst"``), so a
stage's mask and a checkpoint can say which genes are which.

The forward step ``ihu_forward`` is compiled and runs over all modules at once,
reading incoming connections from a CSR table grouped by destination
(summation in connection order, so results are reproducible). A module type is
an integer code; adding a type means one more branch in ``_module_output`` and
one entry in ``MODULE_TYPES`` — the GA only ever sees the flat vector.

Default module [default, Téllez & Angulo 2008]:
    y_i(t) = tanh(w_own x_own(t) + sum_j w_ij y_j(t-1) + w_ii y_i(t-1) + b_i)
An inactive module (not yet introduced by a stage) outputs 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numba import njit

KINDS = ("sensor", "actuator")
MODULE_TYPES = {"tanh": 0}          # type name -> kernel code
PARAMS_PER_TYPE = {"tanh": 3}       # genes per module: w_own, w_ii, b_i


class Module(NamedTuple):
    """One IHU: ``name`` (unique), ``kind`` (sensor | actuator), ``type`` (module model)."""

    name: str
    kind: str
    type: str = "tanh"


class Connection(NamedTuple):
    """A directed link: ``dst`` receives ``w * y_src(t-1)``."""

    src: str
    dst: str


class NetworkArrays(NamedTuple):
    """Kernel view of a network (all int64 index arrays into the genome)."""

    module_type: np.ndarray   # (n_modules,) code from MODULE_TYPES
    p_own: np.ndarray         # (n_modules,) index of w_own
    p_self: np.ndarray        # (n_modules,) index of w_ii
    p_bias: np.ndarray        # (n_modules,) index of b_i
    in_ptr: np.ndarray        # (n_modules + 1,) CSR row pointer over incoming links
    in_src: np.ndarray        # (n_links,) source module of each incoming link
    in_param: np.ndarray      # (n_links,) genome index of its weight


@dataclass(frozen=True)
class Network:
    """An IHU network: modules, connections, the genome layout and kernel arrays.

    Build it with ``build_network``; do not construct directly.
    """

    modules: tuple[Module, ...]
    connections: tuple[Connection, ...]
    slices: dict[str, slice] = field(repr=False)
    arrays: NetworkArrays = field(repr=False)

    @property
    def n_modules(self) -> int:
        return len(self.modules)

    @property
    def n_params(self) -> int:
        return max(s.stop for s in self.slices.values())

    @property
    def module_index(self) -> dict[str, int]:
        return {m.name: i for i, m in enumerate(self.modules)}

    @property
    def module_names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.modules)

    def __eq__(self, other: object) -> bool:
        return (isinstance(other, Network) and self.modules == other.modules
                and self.connections == other.connections)

    def __hash__(self) -> int:
        return hash((self.modules, self.connections))

    def step(self, params: np.ndarray, x: np.ndarray, y_prev: np.ndarray,
             active: np.ndarray | None = None) -> np.ndarray:
        """One forward step: outputs ``y(t)`` (n_modules,) from ``x(t)`` and ``y(t-1)``."""
        params = _as_f8(params, (self.n_params,), "params")
        x = _as_f8(x, (self.n_modules,), "x")
        y_prev = _as_f8(y_prev, (self.n_modules,), "y_prev")
        if active is None:
            active = np.ones(self.n_modules, dtype=np.bool_)
        active = np.ascontiguousarray(active, dtype=np.bool_)
        if active.shape != (self.n_modules,):
            raise ValueError(f"active must have shape ({self.n_modules},), got {active.shape}")
        out = np.zeros(self.n_modules)
        ihu_forward(self.arrays, params, x, y_prev, active, out)
        return out


def connection_name(src: str, dst: str) -> str:
    """Slice name of a connection's weight."""
    return f"{src}->{dst}"


def _as_f8(a: np.ndarray, shape: tuple[int, ...], name: str) -> np.ndarray:
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    return a


def build_network(modules: Sequence[Module], connections: Sequence[Connection]) -> Network:
    """Validate modules and connections and lay out the flat parameter vector.

    Raises ``ValueError`` for a duplicate or empty name, an unknown kind or
    type, a connection naming an unknown module, a self-connection (the
    module's own recurrence is ``w_ii``) or a duplicate connection.
    """
    modules = tuple(Module(*m) for m in modules)
    connections = tuple(Connection(*c) for c in connections)
    if not modules:
        raise ValueError("a network needs at least one module")
    index: dict[str, int] = {}
    for m in modules:
        if not m.name or "->" in m.name:
            raise ValueError(f"module name must be non-empty and not contain '->': {m.name!r}")
        if m.name in index:
            raise ValueError(f"duplicate module name {m.name!r}")
        if m.kind not in KINDS:
            raise ValueError(f"module {m.name!r}: kind must be one of {KINDS}, got {m.kind!r}")
        if m.type not in MODULE_TYPES:
            raise ValueError(f"module {m.name!r}: type must be one of "
                             f"{tuple(MODULE_TYPES)}, got {m.type!r}")
        index[m.name] = len(index)
    seen = set()
    for c in connections:
        for end in (c.src, c.dst):
            if end not in index:
                raise ValueError(f"connection {connection_name(*c)}: unknown module {end!r}")
        if c.src == c.dst:
            raise ValueError(f"connection {connection_name(*c)}: a module's own recurrence "
                             "is its w_ii, not a connection")
        if c in seen:
            raise ValueError(f"duplicate connection {connection_name(*c)}")
        seen.add(c)

    slices: dict[str, slice] = {}
    pos = 0
    n = len(modules)
    p_own = np.zeros(n, np.int64)
    p_self = np.zeros(n, np.int64)
    p_bias = np.zeros(n, np.int64)
    for i, m in enumerate(modules):
        k = PARAMS_PER_TYPE[m.type]
        slices[m.name] = slice(pos, pos + k)
        p_own[i], p_self[i], p_bias[i] = pos, pos + 1, pos + 2
        pos += k
    conn_param = np.zeros(len(connections), np.int64)
    for j, c in enumerate(connections):
        slices[connection_name(*c)] = slice(pos, pos + 1)
        conn_param[j] = pos
        pos += 1
    # CSR grouped by destination, connection order kept inside each group
    dst = np.array([index[c.dst] for c in connections], np.int64)
    src = np.array([index[c.src] for c in connections], np.int64)
    order = np.argsort(dst, kind="stable")
    in_ptr = np.zeros(n + 1, np.int64)
    np.add.at(in_ptr, dst + 1, 1)
    in_ptr = np.cumsum(in_ptr)
    arrays = NetworkArrays(
        module_type=np.array([MODULE_TYPES[m.type] for m in modules], np.int64),
        p_own=p_own, p_self=p_self, p_bias=p_bias,
        in_ptr=in_ptr, in_src=np.ascontiguousarray(src[order]),
        in_param=np.ascontiguousarray(conn_param[order]))
    return Network(modules, connections, slices, arrays)


@njit(cache=True)
def _module_output(kind, w_own, w_self, bias, x_own, y_self, s_in):
    """Output of one module given its parameters and summed input ``s_in``."""
    # kind 0: the default tanh module; further types add branches here
    return math.tanh(w_own * x_own + s_in + w_self * y_self + bias)


@njit(cache=True)
def ihu_forward(arrs, params, x, y_prev, active, y_out):
    """y_out[i] = module i's output at t from x[i] (its own input) and y_prev = y(t-1).

    arrs: NetworkArrays; params (n_params,); x, y_prev, y_out (n_modules,);
    active (n_modules,) bool — inactive modules output 0. y_out must not alias y_prev.
    """
    for i in range(arrs.module_type.shape[0]):
        if not active[i]:
            y_out[i] = 0.0
            continue
        s = 0.0
        for k in range(arrs.in_ptr[i], arrs.in_ptr[i + 1]):
            s += params[arrs.in_param[k]] * y_prev[arrs.in_src[k]]
        y_out[i] = _module_output(arrs.module_type[i], params[arrs.p_own[i]],
                                  params[arrs.p_self[i]], params[arrs.p_bias[i]],
                                  x[i], y_prev[i], s)
