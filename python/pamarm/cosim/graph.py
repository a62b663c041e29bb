"""The co-simulation graph: units, connections by variable name, unit checks, algebraic loops.

System.connect('valve1.mdot', 'chamber1.mdot_in') links an output to an input; one output may
feed many inputs (fan-out), an input has at most one source. compile() checks every name,
converts between units of the same dimension (kPa -> Pa) and refuses the rest, finds cycles
of direct feedthrough that no connection marked loop_breaker cuts, and returns a Wiring:
index arrays into one signal vector that the master uses on every step.
"""

import difflib
from dataclasses import dataclass

import numpy as np

from .element import Element
from .failures import GraphError
from ..units import conversion


@dataclass(frozen=True)
class Connection:
    """An output of one unit wired to an input of another."""

    source: str
    target: str
    loop_breaker: bool = False
    check_units: bool = True

    @property
    def label(self) -> str:
        return f"{self.source} -> {self.target}"


@dataclass
class InputPlan:
    """How one unit's inputs are gathered from the signal vector: u[positions] = scale * Y[sources] + offset."""

    positions: np.ndarray
    sources: np.ndarray
    scale: np.ndarray
    offset: np.ndarray
    contiguous: bool
    converts: bool

    def gather(self, signals: np.ndarray, u: np.ndarray) -> None:
        """Write the connected inputs of a unit from the signal vector."""
        if self.contiguous:
            np.take(signals, self.sources, out=u)
            if self.converts:
                u *= self.scale
                u += self.offset
        elif self.positions.size:
            values = signals[self.sources]
            if self.converts:
                values = values * self.scale + self.offset
            u[self.positions] = values


@dataclass
class Wiring:
    """A compiled system: units, the signal vector layout, input plans and the feedthrough order."""

    elements: list
    signals: np.ndarray
    signal_names: list
    signal_units: list
    offsets: list
    plans: list
    coupled: np.ndarray
    feedthrough_order: list


def _split(name: str, label: str):
    unit, dot, variable = name.partition(".")
    if not dot or not unit or not variable:
        raise GraphError(f"connection {label}: {name!r} is not 'unit.variable'")
    return unit, variable


def _hint(name, known):
    close = difflib.get_close_matches(name, list(known), n=3)
    return f"did you mean {', '.join(close)}?" if close else f"known: {', '.join(known) or '(none)'}"


class System:
    """A set of named units and the connections between their variables."""

    def __init__(self, name: str = "system"):
        self.name = name
        self.elements: dict[str, Element] = {}
        self.connections: list[Connection] = []

    def add(self, element: Element) -> Element:
        """Add a unit (FmuSlave or Python block); names are unique and contain no dot."""
        if "." in element.name or not element.name:
            raise GraphError(f"unit name {element.name!r}: expected a non-empty name without '.'")
        if element.name in self.elements:
            raise GraphError(f"unit name {element.name!r}: already in the system")
        self.elements[element.name] = element
        return element

    def connect(self, source: str, target: str, *, loop_breaker: bool = False, check_units: bool = True):
        """Wire output 'unit.variable' to input 'unit.variable'; names are checked by compile()."""
        connection = Connection(source, target, loop_breaker, check_units)
        self.connections.append(connection)
        return connection

    def _resolve(self, name, label, kind):
        unit, variable = _split(name, label)
        element = self.elements.get(unit)
        if element is None:
            raise GraphError(f"connection {label}: no unit {unit!r} ({_hint(unit, self.elements)})")
        ports = element.outputs if kind == "output" else element.inputs
        if variable not in ports:
            other = element.inputs if kind == "output" else element.outputs
            what = f"{variable!r} is an {'input' if kind == 'output' else 'output'}" if variable in other else None
            raise GraphError(f"connection {label}: unit {unit!r} has no {kind} {variable!r} "
                             f"({what or _hint(variable, ports)})")
        return element, ports.index(variable)

    def compile(self) -> Wiring:
        """Check the connections and lay out the signal vector; raises GraphError naming the problem."""
        elements = list(self.elements.values())
        index = {e.name: i for i, e in enumerate(elements)}
        offsets, total = [], 0
        for element in elements:
            offsets.append(total)
            total += len(element.outputs)
        signals = np.zeros(total)
        names = [f"{e.name}.{v}" for e in elements for v in e.outputs]
        units = [u for e in elements for u in e.output_units]
        per_target = {}
        resolved = []
        for connection in self.connections:
            src, k = self._resolve(connection.source, connection.label, "output")
            dst, j = self._resolve(connection.target, connection.label, "input")
            key = (dst.name, j)
            if key in per_target:
                raise GraphError(f"connection {connection.label}: input {connection.target} is already "
                                 f"driven by {per_target[key].source}")
            per_target[key] = connection
            scale, offset = self._unit_conversion(connection, src, k, dst, j)
            resolved.append((connection, index[src.name], k, index[dst.name], j, scale, offset))
        plans = []
        for i, element in enumerate(elements):
            rows = sorted((j, offsets[si] + k, scale, offset)
                          for _, si, k, di, j, scale, offset in resolved if di == i)
            positions = np.array([r[0] for r in rows], dtype=np.intp)
            plans.append(InputPlan(
                positions=positions, sources=np.array([r[1] for r in rows], dtype=np.intp),
                scale=np.array([r[2] for r in rows]), offset=np.array([r[3] for r in rows]),
                contiguous=bool(positions.size == len(element.inputs) and positions.size > 0),
                converts=any(r[2] != 1.0 or r[3] != 0.0 for r in rows)))
        self._check_loops(elements, index, resolved)
        coupled = np.unique(np.array([offsets[si] + k for _, si, k, *_ in resolved], dtype=np.intp))
        order = _feedthrough_order(elements, resolved)
        for element, offset in zip(elements, offsets):
            element.bind_outputs(signals[offset:offset + len(element.outputs)])
        return Wiring(elements, signals, names, units, offsets, plans, coupled, order)

    def _unit_conversion(self, connection, src, k, dst, j):
        if not connection.check_units:
            return 1.0, 0.0
        source_unit, target_unit = src.output_units[k], dst.input_units[j]
        if source_unit is None and not src.strict_units:
            return 1.0, 0.0
        if target_unit is None and not dst.strict_units:
            return 1.0, 0.0
        try:
            return conversion(source_unit, target_unit, src.unit_definitions, dst.unit_definitions)
        except ValueError as error:
            raise GraphError(f"connection {connection.label}: {error}; fix the units or set "
                             f"check_units = false on this connection") from None

    def _check_loops(self, elements, index, resolved):
        """Raise GraphError for a cycle of direct feedthrough not cut by a loop_breaker connection."""
        edges = {}
        for connection, si, k, di, j, _, _ in resolved:
            if not connection.loop_breaker:
                edges.setdefault(("out", si, k), []).append(("in", di, j))
        for i, element in enumerate(elements):
            for k, inputs in enumerate(element.feedthrough):
                for j in inputs:
                    edges.setdefault(("in", i, j), []).append(("out", i, k))
        colour = {}

        def name(node):
            kind, i, n = node
            element = elements[i]
            return f"{element.name}.{(element.outputs if kind == 'out' else element.inputs)[n]}"

        for start in list(edges):
            if colour.get(start):
                continue
            path = [(start, iter(edges.get(start, ())))]
            colour[start] = 1
            while path:
                node, children = path[-1]
                child = next(children, None)
                if child is None:
                    colour[node] = 2
                    path.pop()
                elif colour.get(child) == 1:
                    nodes = [n for n, _ in path]
                    cycle = nodes[nodes.index(child):] + [child]
                    raise GraphError("direct-feedthrough loop without a loop breaker: "
                                     + " -> ".join(name(n) for n in cycle)
                                     + "; mark one of its connections with loop_breaker = true")
                elif not colour.get(child):
                    colour[child] = 1
                    path.append((child, iter(edges.get(child, ()))))


def _feedthrough_order(elements, resolved):
    """Units with feedthrough in dependency order; units in a cycle between units (but not
    between variables) are repeated as often as the cycle is long, which settles them."""
    members = [i for i, e in enumerate(elements) if e.has_feedthrough]
    member_set = set(members)
    successors = {i: set() for i in members}
    for connection, si, k, di, j, _, _ in resolved:
        if connection.loop_breaker or si not in member_set or di not in member_set:
            continue
        if elements[si].feedthrough[k] and any(j in deps for deps in elements[di].feedthrough):
            successors[si].add(di)
    components = _strongly_connected(members, successors)
    order = []
    for component in components:
        order.extend(sorted(component) * len(component))
    return order


def _strongly_connected(nodes, successors):
    """Tarjan's algorithm; returns the components in topological order (sources first)."""
    index, low, on_stack, stack, result, counter = {}, {}, set(), [], [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in successors[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            result.append(component)

    for v in nodes:
        if v not in index:
            visit(v)
    return result[::-1]
