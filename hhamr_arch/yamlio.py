"""The project's one YAML reader: safe, strict about duplicates, and clear about failures.

Every YAML file the project reads (scenarios, controller and behaviour files, coordination
files, training and evaluation configs, run-folder manifests) goes through :func:`load_yaml`
or :func:`loads_yaml`. *Our choice*: one loader, kept in the simulator-free library
``hhamr_arch`` so that ``hhamr_env`` can use it too without taking any controller logic (this
module imports only PyYAML and :mod:`hhamr_arch.errors`).

What it guarantees:

- **Safe.** A :class:`yaml.SafeLoader` subclass (the C-accelerated ``CSafeLoader`` when PyYAML
  was built with libyaml): no ``!!python/...`` tags, nothing executes from data.
- **Duplicate keys refused.** YAML says mapping keys are unique, but PyYAML silently keeps
  the last one; a repeated ``hold:`` or ``robots:`` block would then silently replace the
  first. Here it is an error naming both lines. Merge keys (``<<: *base``) may still be
  overridden by an explicit key, as YAML 1.1 specifies.
- **Errors name the file, the line and column, and the problem**, e.g.::

      configs/controllers/baseline.yaml: line 12, column 3: found duplicate key 'hold'
      (first at line 9, column 3); remove one of them

  A missing file, a directory, a file that is not UTF-8 text (a binary file), a file larger
  than :data:`MAX_BYTES` and an empty document each give their own message. All of them are
  :class:`YamlError`, a :class:`~hhamr_arch.errors.SpecError` whose ``source`` is the file.

**Files that extend another** (:func:`load_yaml_extends`, used for controller files): a
top-level ``extends: OTHER`` reads ``OTHER`` first and patches it with this file. *Our
choice* of merge rule, the one of most config systems (Hydra, Helm values, Kustomize's
strategic merge without its list keys): mappings are merged key by key, recursively; any other
value (a list, a number, a string, null) replaces the base's; a top-level ``remove:`` list of
dotted paths (``behaviours.wander``, ``submissions.go_to_a.fatigue.seek_a``) deletes those keys
after the merge (each path must exist). Keys named in ``append=`` (controller files:
``imports``) are the exception: their lists are the base's followed by this file's new
entries. ``OTHER`` is a path relative to the extending file's folder, or the name of a shipped
file when it does not end in ``.yaml`` (``baseline`` is ``configs/controllers/baseline.yaml``,
``baseline/behaviours`` its behaviours file); a base may extend another, a cycle is an error.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Collection, Hashable, Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from hhamr_arch.errors import Issue, SpecError

__all__ = [
    "MAX_BYTES",
    "SafeUniqueLoader",
    "YamlError",
    "load_yaml",
    "load_yaml_extends",
    "loads_yaml",
    "merge_documents",
]

#: Largest YAML file read, in bytes. *Our choice*: the largest shipped file is a few kB; a
#: limit keeps a mistyped path to a huge log or data file from exhausting memory.
MAX_BYTES = 16 * 1024 * 1024

_BaseLoader: type[yaml.SafeLoader] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class YamlError(SpecError):
    """A YAML file cannot be read or parsed.

    Args:
        message: What is wrong, and how to fix it where that is not obvious.
        source: The file (or other source) name.
        line: 1-based line of the problem, if known.
        column: 1-based column of the problem, if known.

    Attributes:
        line: 1-based line, or ``None``.
        column: 1-based column, or ``None``.

    """

    def __init__(
        self,
        message: str,
        *,
        source: str | None,
        line: int | None = None,
        column: int | None = None,
    ):
        self.line = line
        self.column = column
        where = ""
        if line is not None:
            where = f"line {line}, column {column}: " if column is not None else f"line {line}: "
        super().__init__([Issue("", where + message)], source=source)

    def __reduce__(self) -> tuple[Any, ...]:
        return (_rebuild_spec_error, (self.issues, self.source))


def _rebuild_spec_error(issues: tuple[Issue, ...], source: str | None) -> SpecError:
    return SpecError(list(issues), source=source)


class SafeUniqueLoader(_BaseLoader):  # type: ignore[valid-type,misc]
    """A safe YAML loader that refuses duplicate mapping keys and unhashable keys."""


def _mark(m: Any) -> str:
    return f"line {m.line + 1}, column {m.column + 1}"


def _construct_key(loader: SafeUniqueLoader, node: yaml.MappingNode, key_node: yaml.Node) -> Any:
    # a mapping key, refused unless it is a plain (hashable) value
    key = loader.construct_object(key_node, deep=True)
    if not isinstance(key, Hashable):
        raise yaml.constructor.ConstructorError(
            "in this mapping",
            node.start_mark,
            f"found a key that is a {type(key).__name__}; keys must be plain values",
            key_node.start_mark,
        )
    return key


def _construct_mapping(loader: SafeUniqueLoader, node: yaml.MappingNode) -> dict[Any, Any]:
    # Check the keys written in this mapping itself first: keys brought in by a merge key
    # (``<<``) may legitimately be overridden, so duplicates are looked for before merging.
    seen: dict[Any, Any] = {}
    for key_node, _ in node.value:
        if key_node.tag == "tag:yaml.org,2002:merge":
            continue
        key = _construct_key(loader, node, key_node)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None,
                None,
                f"found duplicate key {key!r} (first at {_mark(seen[key])}); remove one of them",
                key_node.start_mark,
            )
        seen[key] = key_node.start_mark
    loader.flatten_mapping(node)
    out: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = _construct_key(loader, node, key_node)
        out[key] = loader.construct_object(value_node, deep=True)
    return out


SafeUniqueLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _yaml_error(err: yaml.YAMLError, source: str, what: str) -> YamlError:
    mark = getattr(err, "problem_mark", None) or getattr(err, "context_mark", None)
    problem = getattr(err, "problem", None)
    context = getattr(err, "context", None)
    if problem is None:
        text = str(err).strip()
    else:
        text = str(problem)
        ctx_mark = getattr(err, "context_mark", None)
        if context:
            where = f" at {_mark(ctx_mark)}" if ctx_mark is not None else ""
            if text.startswith("but "):
                text = f"{context}{where}, {text}"
            else:
                text = f"{text} ({context}{where})"
    msg = f"invalid YAML in the {what}: {text}"
    if mark is None:
        return YamlError(msg, source=source)
    return YamlError(msg, source=source, line=mark.line + 1, column=mark.column + 1)


def loads_yaml(
    text: str, source: str = "<string>", *, what: str = "YAML document", allow_empty: bool = False
) -> Any:
    """Parse one YAML document from text with the project's safe, duplicate-refusing loader.

    Args:
        text: The YAML text.
        source: Name used in error messages (usually the file it came from).
        what: What the document is ("controller config", "scenario"), used in messages.
        allow_empty: Return ``None`` for an empty document instead of raising.

    Returns:
        The parsed document (mapping, list or scalar).

    Raises:
        YamlError: On a syntax error, a duplicate or unhashable key, an unsafe tag, several
            documents, or an empty document; the message names ``source``, line and column.

    """
    try:
        data = yaml.load(text, Loader=SafeUniqueLoader)
    except yaml.YAMLError as err:
        raise _yaml_error(err, source, what) from None
    except RecursionError:
        raise YamlError(f"the {what} is nested too deeply to be read", source=source) from None
    if data is None and not allow_empty:
        raise YamlError(
            f"the {what} is empty (or only comments/null); expected a YAML mapping", source=source
        )
    return data


def load_yaml(
    path: str | Path,
    *,
    what: str = "YAML file",
    allow_empty: bool = False,
    mapping: bool = False,
) -> Any:
    """Read and parse one YAML file with the project's safe, duplicate-refusing loader.

    Args:
        path: The file.
        what: What the file is ("controller config", "scenario"), used in messages.
        allow_empty: Return ``None`` for an empty file instead of raising.
        mapping: Require the top level to be a mapping.

    Returns:
        The parsed document.

    Raises:
        YamlError: If the file is missing, is a directory, cannot be read, is larger than
            :data:`MAX_BYTES`, is not UTF-8 text, is empty, or is not valid YAML; the message
            names the file (and line and column where known).

    """
    p = Path(path)
    source = str(path)
    if not p.exists():
        raise YamlError(
            f"{what} not found (no such file; check the path, relative paths are taken from "
            f"the current directory {Path.cwd()})",
            source=source,
        )
    if p.is_dir():
        raise YamlError(f"{what} path is a directory, expected a YAML file", source=source)
    try:
        size = p.stat().st_size
        if size > MAX_BYTES:
            raise YamlError(
                f"{what} is {size} bytes, larger than the {MAX_BYTES}-byte limit for YAML files;"
                " is this the right file?",
                source=source,
            )
        raw = p.read_bytes()
    except OSError as err:
        raise YamlError(f"cannot read the {what}: {err.strerror or err}", source=source) from None
    if b"\x00" in raw:
        raise YamlError(
            f"the {what} is a binary file (it contains NUL bytes), not YAML text", source=source
        )
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise YamlError(
            f"the {what} is not UTF-8 text (byte 0x{raw[err.start]:02x} at offset {err.start} "
            "cannot be decoded); is it a binary file? Save it as UTF-8",
            source=source,
            line=line,
        ) from None
    data = loads_yaml(text, source, what=what, allow_empty=allow_empty)
    if mapping and data is not None and not isinstance(data, Mapping):
        raise YamlError(
            f"the {what} must be a YAML mapping (key: value lines) at the top level, "
            f"got a {type(data).__name__}",
            source=source,
        )
    return data


def merge_documents(base: Any, patch: Any, *, append: Collection[str] = (), path: str = "") -> Any:
    """Return ``base`` patched with ``patch`` (see the module docstring for the rule).

    Args:
        base: The base document.
        patch: The patch: mappings merge key by key, anything else replaces.
        append: Keys whose lists are concatenated (the base's, then the patch's new entries).
        path: Dotted path of ``base`` (for the recursion).

    Returns:
        A new document; neither argument is modified.

    """
    if not (isinstance(base, Mapping) and isinstance(patch, Mapping)):
        if path.rpartition(".")[2] in append and isinstance(base, list) and isinstance(patch, list):
            return [*base, *(x for x in patch if x not in base)]
        return patch
    out = dict(base)
    for key, value in patch.items():
        sub = f"{path}.{key}" if path else str(key)
        out[key] = (
            merge_documents(base[key], value, append=append, path=sub) if key in base else value
        )
    return out


def _remove_paths(doc: dict[str, Any], paths: Any, source: str) -> dict[str, Any]:
    if not isinstance(paths, list) or not all(isinstance(p, str) and p for p in paths):
        raise SpecError(
            [Issue("remove", "must be a list of dotted key paths, e.g. [behaviours.wander]")],
            source=source,
        )
    issues = []
    for i, dotted in enumerate(paths):
        node: Any = doc
        keys = dotted.split(".")
        for depth, key in enumerate(keys):
            if not isinstance(node, dict) or key not in node:
                known = sorted(map(str, node)) if isinstance(node, dict) else []
                where = ".".join(keys[:depth]) or "the top level"
                issues.append(
                    Issue(f"remove[{i}]", f"'{dotted}': no key '{key}' in {where}; keys: {known}")
                )
                break
            if depth == len(keys) - 1:
                del node[key]
            else:
                node[key] = node = dict(node[key])
    if issues:
        raise SpecError(issues, source=source)
    return doc


def load_yaml_extends(
    path: str | Path,
    *,
    what: str = "YAML file",
    named: Callable[[str], Path] | None = None,
    append: Collection[str] = (),
    rebase: Callable[[dict[str, Any], Path], dict[str, Any]] | None = None,
) -> tuple[Any, list[Path]]:
    """Read a YAML mapping, resolving ``extends:`` and ``remove:`` (see the module docstring).

    Args:
        path: The file.
        what: What the file is, for messages.
        named: Maps a name that does not end in ``.yaml`` (``baseline``,
            ``baseline/behaviours``) to a shipped file; None takes every ``extends:`` as a path.
        append: Keys whose lists are concatenated instead of replaced.
        rebase: Called with each *base* document and its folder before merging, to make the
            base's relative file references absolute (they are relative to the base's folder,
            not to the extending file's).

    Returns:
        The merged document (without ``extends`` and ``remove``) and the files read, the
        given one first; a top level that is not a mapping is returned as it is.

    Raises:
        YamlError: For a file that cannot be read (see :func:`load_yaml`).
        SpecError: For an ``extends:`` that is not a string, names no file, or makes a cycle,
            and for a ``remove:`` path that does not exist; naming the file and the field.

    """
    chain: list[Path] = []
    p = Path(path)
    top = load_yaml(p, what=what)
    if not isinstance(top, Mapping):  # left to the caller's schema check and its words
        return top, [p.resolve()]
    doc: dict[str, Any] = dict(top)
    chain.append(p.resolve())
    layers = [(p, doc)]
    while "extends" in doc:
        ref, source = doc["extends"], str(layers[-1][0])
        if not isinstance(ref, str) or not ref.strip():
            raise SpecError(
                [Issue("extends", "must be a file path (relative to this file) or a shipped name")],
                source=source,
            )
        if named is not None and not ref.endswith((".yaml", ".yml")):
            base_path = named(ref)  # a shipped name
        else:
            # lexically normalised, so messages name ``baseline/core.yaml``, not ``missions/../``
            base_path = Path(os.path.normpath(layers[-1][0].parent / Path(ref).expanduser()))
        if base_path.resolve() in chain:
            cycle = " -> ".join(str(c) for c in [*chain, base_path.resolve()])
            raise SpecError([Issue("extends", f"extends itself: {cycle}")], source=source)
        if not base_path.is_file():
            raise SpecError(
                [
                    Issue(
                        "extends",
                        f"'{ref}' is not a file ({base_path}); give a path relative to "
                        f"{layers[-1][0].parent} or a shipped name such as 'baseline'",
                    )
                ],
                source=source,
            )
        doc = dict(load_yaml(base_path, what=what, mapping=True))
        chain.append(base_path.resolve())
        layers.append((base_path, doc))
    merged: dict[str, Any] = {}
    for i, (file, layer) in enumerate(reversed(layers)):
        body = {k: v for k, v in layer.items() if k not in ("extends", "remove")}
        if rebase is not None and i < len(layers) - 1:
            body = rebase(body, file.parent)
        merged = merge_documents(merged, body, append=append) if merged else body
        if "remove" in layer:
            merged = _remove_paths(merged, layer["remove"], str(file))
    return merged, chain


def defining_file(files: Sequence[Path], field: str) -> Path | None:
    """Return the file of an ``extends:`` chain that writes the entry an issue's ``field`` names.

    A merged document's issue (``behaviours.align_dock.params.site``) is located in the first
    file of ``files`` (the chain as :func:`load_yaml_extends` returns it, the extending file
    first) that writes that entry: the section and the name under it (``behaviours`` /
    ``align_dock``), or the section alone for a one-part field. Only called on an error, so the
    files are simply read again.

    Args:
        files: The chain's files, the extending one first.
        field: The issue's field path (``a.b[2].c``).

    Returns:
        The file, or ``None`` when no file of the chain writes that entry (e.g. a missing one).

    """
    parts = [q for q in field.replace("[", ".").replace("]", "").split(".") if q][:2]
    if not parts:
        return None
    for f in files:
        try:
            node: Any = load_yaml(f)
        except SpecError:
            return None
        for q in parts:
            if not isinstance(node, Mapping) or q not in node:
                break
            node = node[q]
        else:
            return f
    return None
