"""Connection graph: direct-feedthrough dependencies, algebraic loops, exchange order.

Nodes are variables `instance.name`. Edges: every connection (output -> input) and, inside
an FMU, every declared direct dependency (input -> output, from ModelStructure; an output
without a `dependencies` attribute depends on every input, as FMI 2.0 says). A cycle in
this graph is a real algebraic loop. Otherwise the outputs get a level (longest path from
a state-only output), which orders the exchange of values at a communication point and the
Gauss-Seidel stepping order of the instances (`stepping_order`).
"""
from __future__ import annotations

from collections import defaultdict


class AlgebraicLoopError(Exception):
    """A cycle of direct feedthrough through connections; `cycle` lists the variables."""

    def __init__(self, cycle):
        super().__init__("algebraic loop: " + " -> ".join(cycle))
        self.cycle = cycle


def feedthrough(description) -> dict:
    """{output name: [input names it depends on directly]} for one modelDescription."""
    inputs = [v.name for v in description.modelVariables if v.causality == "input"]
    result = {v.name: list(inputs) for v in description.modelVariables if v.causality == "output"}
    for unknown in description.outputs:
        if unknown.dependencies is not None:
            result[unknown.variable.name] = [d.name for d in unknown.dependencies
                                             if d.causality == "input"]
    return result


def variable_graph(components, connections) -> dict:
    edges = defaultdict(list)
    for connection in connections:
        edges[f"{connection.source}.{connection.output}"].append(
            f"{connection.target}.{connection.input}")
    for component in components:
        for output, inputs in feedthrough(component.description).items():
            for name in inputs:
                edges[f"{component.name}.{name}"].append(f"{component.name}.{output}")
    return edges


def find_cycle(edges) -> list | None:
    """A cycle of the directed graph as a list of nodes (first == last), or None."""
    white, grey, black = 0, 1, 2
    colour, parent = defaultdict(int), {}
    nodes = set(edges) | {n for targets in edges.values() for n in targets}
    for start in sorted(nodes):
        if colour[start] != white:
            continue
        stack = [(start, iter(edges.get(start, ())))]
        colour[start] = grey
        while stack:
            node, children = stack[-1]
            for child in children:
                if colour[child] == grey:
                    cycle = [child, node]
                    while cycle[-1] != child:
                        cycle.append(parent[cycle[-1]])
                    return cycle[::-1]
                if colour[child] == white:
                    colour[child], parent[child] = grey, node
                    stack.append((child, iter(edges.get(child, ()))))
                    break
            else:
                colour[node] = black
                stack.pop()
    return None


def levels(edges) -> dict:
    """Longest-path level of every node of an acyclic graph (sources at 0)."""
    incoming = defaultdict(list)
    nodes = set(edges) | {n for targets in edges.values() for n in targets}
    for source, targets in edges.items():
        for target in targets:
            incoming[target].append(source)
    level = {}

    def visit(node):
        if node not in level:
            level[node] = 0
            level[node] = max((visit(p) + 1 for p in incoming[node]), default=0)
        return level[node]

    for node in sorted(nodes):
        visit(node)
    return level


def stepping_order(components, connections) -> list:
    """Gauss-Seidel order: an instance steps after those whose state outputs (outputs with
    no direct feedthrough, valid at t + h right after their step) it reads, but a source
    (an instance that reads no connection, e.g. a prescribed motion) steps after those
    that read it: nothing couples back to it, and its readers step from its values of
    time t, where FMI 2 places input derivatives (a Taylor expansion about the step's
    start) and a sampled controller samples. Ties and cycles are broken by the scenario's
    order (a source never breaks one: it waits for its readers)."""
    names = [c.name for c in components]
    state_outputs = {c.name: {o for o, inputs in feedthrough(c.description).items() if not inputs}
                     for c in components}
    sources = set(names) - {c.target for c in connections}
    after = defaultdict(set)
    for connection in connections:
        if connection.source != connection.target and \
                connection.output in state_outputs[connection.source]:
            if connection.source in sources:
                after[connection.source].add(connection.target)
            else:
                after[connection.target].add(connection.source)
    order, remaining = [], list(names)
    while remaining:
        ready = [n for n in remaining if not (after[n] & set(remaining))] or \
            [n for n in remaining if n not in sources] or remaining        # a cycle
        order.append(ready[0])
        remaining.remove(ready[0])
    return order


def analyse(components, connections):
    """(exchange levels {connection: level}, Gauss-Seidel instance order), or raise
    AlgebraicLoopError naming the cycle."""
    edges = variable_graph(components, connections)
    cycle = find_cycle(edges)
    if cycle:
        raise AlgebraicLoopError(cycle)
    level = levels(edges)
    exchange = {c: level[f"{c.source}.{c.output}"] for c in connections}
    return exchange, stepping_order(components, connections)
