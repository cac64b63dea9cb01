"""The module graph: no import circle, function-level imports included (grimp reads them all).

import-linter's contracts in pyproject.toml keep the layers (``lint-imports`` in CI); this test
checks the stronger property that no two modules import each other, even through others and
even inside one layer.
"""

import grimp


def _circles(graph) -> list:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index, low, on_stack, stack, found = {}, {}, set(), [], []

    def visit(module):
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for imported in graph.find_modules_directly_imported_by(module):
            if imported not in index:
                visit(imported)
                low[module] = min(low[module], low[imported])
            elif imported in on_stack:
                low[module] = min(low[module], index[imported])
        if low[module] == index[module]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == module:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    return found


def test_the_module_graph_has_no_import_circle():
    graph = grimp.build_graph("roadss", include_external_packages=False)
    assert len(graph.modules) > 50  # the whole package was read
    assert _circles(graph) == []


def test_the_circle_finder_finds_a_circle():
    # the check above can fail: a graph with a circle a -> b -> c -> a and a tail d -> a
    graph = grimp.ImportGraph()
    for importer, imported in (("a", "b"), ("b", "c"), ("c", "a"), ("d", "a")):
        graph.add_import(importer=importer, imported=imported)
    assert _circles(graph) == [["a", "b", "c"]]
