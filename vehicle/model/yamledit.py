"""Single values of a vehicle file rewritten in place, in its text and its composed nodes.

:func:`replace_values` writes new values where old ones stood (every other byte of the text
kept) and gives the node tree with the same edits, sharing every node it did not change with
the tree it came from, so that :func:`vehicle.model.yamlfile.build` with the memo of the
first build builds only the edited sections (``vehicle.model.files.with_values``: a batch
flight's perturbed vehicle).
"""

from __future__ import annotations

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from vehicle.model.yamlfile import Context, VehicleFileError, _join, _show

__all__ = ["replace_values", "shared_nodes"]


def replace_values(text: str, root: MappingNode, edits, source: str,
                   shared: set[int] | None = None) -> tuple[str, MappingNode]:
    """Write new values in place of single values of a file, in its text and its nodes.

    Parameters
    ----------
    text, root : str, MappingNode
        The file's text and its composed root (:func:`compose_file`).
    edits : iterable of (tuple of str, value)
        Key paths (list items by index, as text) and the plain value (number, bool, text) to
        write at each; each path must lead to a single value of the file.
    source : str
        The file's name, for messages.
    shared : set of int, optional
        :func:`shared_nodes` of ``root`` (found here when not given).

    Returns
    -------
    (str, MappingNode)
        The text with each value written in its place (every other byte kept: comments,
        layout), and ``root`` with the same edits: the nodes on the edited paths are new, every
        other node is ``root``'s own (so :func:`build` with the memo of ``root``'s build
        builds only the edited sections).

    Raises
    ------
    VehicleFileError
        A path that leads to no single value (or to one that YAML aliases), or a value that
        does not read back as itself.
    """
    ctx = Context(source)
    shared = shared_nodes(root) if shared is None else shared
    spans = []
    for keys, value in edits:
        where = ".".join(map(str, keys))
        vtext = yaml.dump(value, Dumper=_DUMPER, default_flow_style=True, width=10**9,
                          default_style='"' if isinstance(value, str) else None)
        vtext = vtext[:-5] if vtext.endswith("\n...\n") else vtext
        vtext = vtext.strip()
        new = yaml.compose(vtext, Loader=_LOADER)
        back = ctx.scalar(new) if isinstance(new, ScalarNode) else None
        if type(back) is not type(value) or back != value:
            raise VehicleFileError(f"{source}: {where}: {value!r} is not a single value "
                                   "that can be written in place")
        root, old = _swap(ctx, root, tuple(map(str, keys)), new, "")
        start, end = old.start_mark.index, old.end_mark.index
        if id(old) in shared or not _reads_as(text[start:end], old):
            raise VehicleFileError(f"{source}:{old.start_mark.line + 1}: {where}: cannot be "
                                   "written in place (an anchor, alias or tag?)")
        spans.append((start, end, vtext))
    spans.sort()
    for (_s0, e0, _t0), (s1, _e1, _t1) in zip(spans, spans[1:], strict=False):
        if s1 < e0:
            raise VehicleFileError(f"{source}: two edits of one value")
    for start, end, vtext in reversed(spans):
        text = text[:start] + vtext + text[end:]
    return text, root


#: libyaml's parser and emitter when there are.
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _reads_as(span: str, node: ScalarNode) -> bool:
    """Whether ``span`` (a value's text in its file) alone is that plain or quoted value."""
    if span[:1] in ("&", "*", "!", ""):
        return False
    try:
        alone = yaml.compose(span, Loader=_LOADER)
    except yaml.YAMLError:
        return False
    return isinstance(alone, ScalarNode) and (alone.tag, alone.value) == (node.tag, node.value)


def shared_nodes(root: Node) -> set[int]:
    """The ids of the tree's nodes reached twice (an anchored node and its YAML aliases)."""
    seen: set[int] = set()
    twice: set[int] = set()
    todo = [root]
    while todo:
        node = todo.pop()
        if id(node) in seen:
            twice.add(id(node))
            continue
        seen.add(id(node))
        if isinstance(node, MappingNode):
            todo.extend(n for pair in node.value for n in pair)
        elif isinstance(node, SequenceNode):
            todo.extend(node.value)
    return twice


def _swap(ctx: Context, node: Node, keys: tuple[str, ...], new: Node, path: str
          ) -> tuple[Node, ScalarNode]:
    """``node`` with the value at ``keys`` replaced by ``new`` (new nodes on the path only);
    also the value replaced."""
    if not keys:
        if not isinstance(node, ScalarNode):
            raise ctx.fail(node, path, f"is {_show(node)}, not a single value")
        return ScalarNode(new.tag, new.value, node.start_mark, node.end_mark, new.style), node
    k, rest = keys[0], keys[1:]
    where = _join(path, k)
    if isinstance(node, MappingNode):
        for i, (knode, vnode) in enumerate(node.value):
            if isinstance(knode, ScalarNode) and str(knode.value) == k:
                child, old = _swap(ctx, vnode, rest, new, where)
                value = [*node.value[:i], (knode, child), *node.value[i + 1:]]
                return MappingNode(node.tag, value, node.start_mark, node.end_mark,
                                   node.flow_style), old
        raise ctx.fail(node, where, "no such key in the file")
    if isinstance(node, SequenceNode) and k.isdigit() and int(k) < len(node.value):
        i = int(k)
        child, old = _swap(ctx, node.value[i], rest, new, where)
        return SequenceNode(node.tag, [*node.value[:i], child, *node.value[i + 1:]],
                            node.start_mark, node.end_mark, node.flow_style), old
    raise ctx.fail(node, where, f"no such item in {_show(node)}")
