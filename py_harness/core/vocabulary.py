"""Which of the scene format's words a scene uses: the values of every enum that
``footprint info --json`` lists (its ``vocabulary``), found by walking the scene along the
format's JSON Schema (``footprint schema``), so a value is attributed to the enum the schema
says the field holds, not to any field that happens to spell it."""

from __future__ import annotations

from typing import Any, Iterable, Mapping


def _names(node: Any) -> list[str]:
    """The variant names of a schema node, as the renderer's ``names::<T>()`` collects them:
    every ``enum`` and ``const`` string inside it, not those of the types it refers to."""
    out: list[str] = []
    if isinstance(node, Mapping):
        if isinstance(node.get("enum"), list):
            out += [s for s in node["enum"] if isinstance(s, str)]
        if isinstance(node.get("const"), str):
            out.append(node["const"])
        out += [t for t in map(_external_tag, node.get("oneOf") or ()) if t]
        for k, child in node.items():
            if k not in ("enum", "$defs"):
                out += _names(child)
    elif isinstance(node, list):
        for child in node:
            out += _names(child)
    return out


def _external_tag(branch: Any) -> str | None:
    """The name of an externally tagged variant's branch, ``{"name": {...fields}}``: an object
    whose one required property is its only one and is no tag (a ``const`` or ``enum``)."""
    if not isinstance(branch, Mapping):
        return None
    required, props = branch.get("required"), branch.get("properties")
    if not (isinstance(required, list) and len(required) == 1 and isinstance(props, Mapping) and len(props) == 1):
        return None
    field = props.get(required[0])
    if not isinstance(field, Mapping) or "const" in field or "enum" in field:
        return None
    return required[0]


def enum_of_key(schema: Mapping, vocabulary: Mapping[str, Iterable[str]]) -> dict[str, str]:
    """Each vocabulary key's type in the schema's ``$defs``: the smallest one whose names hold
    all the key's names (``antialiasing``'s methods share their type with ``ssaa_grid``'s
    grids). A key with no names, or none that fits, is left out."""
    defs = {name: set(_names(body)) for name, body in schema.get("$defs", {}).items()}
    out = {}
    for key, values in vocabulary.items():
        want = set(values)
        fits = [d for d, names in defs.items() if want and want <= names]
        if fits:
            out[key] = min(fits, key=lambda d: (len(defs[d]), d))
    return out


def uses(scene: Any, schema: Mapping) -> set[tuple[str, str]]:
    """Every (type, value) the scene uses: a string where the schema expects one of that
    ``$defs`` type's variant names, or a field's default where the scene has the object but
    leaves the field out (a scene that says nothing about its wrap mode uses ``repeat``)."""
    defs = schema.get("$defs", {})
    names = {d: set(_names(body)) for d, body in defs.items()}
    found: set[tuple[str, str]] = set()
    seen: set[tuple[int, int, str]] = set()

    def walk(inst: Any, node: Any, owner: str | None) -> None:
        if not isinstance(node, Mapping):
            return
        key = (id(inst), id(node), owner or "")
        if key in seen:  # the same instance through the same branch (oneOf/allOf meet again)
            return
        seen.add(key)
        ref = node.get("$ref")
        if isinstance(ref, str) and ref.startswith("#/$defs/"):
            d = ref.rsplit("/", 1)[1]
            walk(inst, defs.get(d, {}), d)
        if isinstance(inst, str):
            if owner and (inst == node.get("const") or inst in (node.get("enum") or ())) and inst in names[owner]:
                found.add((owner, inst))
        elif isinstance(inst, Mapping):
            props = node.get("properties") or {}
            extra = node.get("additionalProperties")
            for k, v in inst.items():
                if k in props:
                    walk(v, props[k], owner)
                elif isinstance(extra, Mapping):
                    walk(v, extra, owner)
            for k, sub in props.items():
                if k not in inst and isinstance(sub, Mapping) and "default" in sub:
                    walk(sub["default"], sub, owner)
        elif isinstance(inst, list):
            items = node.get("items")
            for i, v in enumerate(inst):
                if isinstance(items, Mapping):
                    walk(v, items, owner)
                elif isinstance(items, list) and i < len(items):
                    walk(v, items[i], owner)
            for i, sub in enumerate(node.get("prefixItems") or ()):
                if i < len(inst):
                    walk(inst[i], sub, owner)
        for k in ("oneOf", "anyOf", "allOf"):
            for branch in node.get(k) or ():
                tag = _external_tag(branch) if k == "oneOf" else None
                if owner and tag and isinstance(inst, Mapping) and tag in inst and tag in names[owner]:
                    found.add((owner, tag))
                walk(inst, branch, owner)

    walk(scene, schema, None)
    return found


def unused(scenes: Iterable[Any], schema: Mapping, vocabulary: Mapping[str, Iterable[str]]) -> dict[str, list[str]]:
    """Per vocabulary key, the values no scene spells out (keys whose type the schema lacks are
    reported whole: a word the format cannot hold is unused too)."""
    types = enum_of_key(schema, vocabulary)
    used: set[tuple[str, str]] = set()
    for s in scenes:
        used |= uses(s, schema)
    out = {}
    for key, values in vocabulary.items():
        t = types.get(key)
        miss = [v for v in values if t is None or (t, v) not in used]
        if miss:
            out[key] = miss
    return out
