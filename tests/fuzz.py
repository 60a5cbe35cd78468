"""Helpers of the fuzz tests that mutate shipped YAML documents (scenarios, controller files).

A document is the plain data ``yaml.safe_load`` gives (dicts, lists, scalars); a *path* is the
tuple of keys and indices from the root to one node.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from typing import Any

from hypothesis import strategies as st

__all__ = ["get_path", "mutated_documents", "node_paths", "strings"]


def node_paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Return the path of every node below ``node`` (depth first, the root left out)."""
    out: list[tuple[Any, ...]] = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += node_paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += node_paths(v, (*prefix, i))
    return out


def get_path(doc: Any, path: tuple[Any, ...]) -> Any:
    """Return the node of ``doc`` at ``path``."""
    for k in path:
        doc = doc[k]
    return doc


def strings(doc: Any) -> list[str]:
    """Return every distinct string value of ``doc``, sorted (the names a file uses)."""
    return sorted({s for p in node_paths(doc) if isinstance(s := get_path(doc, p), str)})


@st.composite
def mutated_documents(
    draw: st.DrawFn,
    docs: Mapping[str, Any],
    ops: Sequence[str],
    odd_values: Sequence[Any],
) -> tuple[str, dict[str, Any]]:
    """Draw one of ``docs`` and apply one to three mutations to a copy of it.

    Operations (those of ``ops``): ``delete`` a node; put one of ``odd_values`` in its place
    (``value``); ``rename`` a string value (a suffix) or a key (``<key>_x``); ``swap`` a value
    for another string of the same document (a reference to another name).

    Returns:
        The document's name and the mutated copy.

    """
    name = draw(st.sampled_from(sorted(docs)))
    doc = copy.deepcopy(docs[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = node_paths(doc)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = get_path(doc, path[:-1])
        key = path[-1]
        op = draw(st.sampled_from(list(ops)))
        current = parent[key]
        if op == "delete":
            del parent[key]
        elif op == "value":
            parent[key] = draw(st.sampled_from(list(odd_values)))
        elif op == "rename" and isinstance(current, str):
            parent[key] = current + draw(st.sampled_from(["_x", "s", ""]))[:2]
        elif op == "rename" and isinstance(parent, dict):
            parent[f"{key}_x"] = parent.pop(key)
        else:  # swap a reference for another name of the same file
            parent[key] = draw(st.sampled_from(strings(docs[name])))
    return name, doc
