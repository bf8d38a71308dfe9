"""The configuration's files and overrides: TOML values, ``section.key=value`` overrides, and validation errors
as one line naming the field, the value and what is allowed.  ``root``: the schema's top model
(:class:`~chuteflow.config.schema.Config`), passed in, so that this module knows no schema.
"""

from __future__ import annotations

import math
import re
import tomllib
from types import UnionType
from typing import Annotated, Any, Literal, Union, get_args, get_origin

from pydantic import BaseModel, ValidationError

from ..errors import ChuteflowError


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return repr(value)


def apply_override(data: dict[str, Any], item: str) -> None:
    """Apply one ``section.key=value`` override (value parsed as TOML, else kept as a string)."""
    if "=" not in item:
        raise ChuteflowError(f"--set {item!r}: expected section.key=value")
    key, raw = item.split("=", 1)
    parts = key.strip().split(".")
    # section.key, or materials.NAME.key (a material's table)
    if not all(parts) or len(parts) != (3 if parts[0] == "materials" else 2):
        raise ChuteflowError(f"--set {item!r}: expected section.key=value (materials.NAME.key=value for a "
                             "material), e.g. contact.friction=0.5")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    section = data
    for name in parts[:-1]:
        section = section.setdefault(name, {})
        if not isinstance(section, dict):
            raise ChuteflowError(f"--set {item!r}: {name!r} is not a section")
    section[parts[-1]] = value


#: the names pydantic gives the members of a union in an error's location (``run.dt.constrained-float``)
_UNION_MEMBER = re.compile(r"(constrained-)?(float|str|int|bool|literal\[.*\])")


def _clean_loc(loc: tuple) -> tuple:
    """An error's location without pydantic's internal names: validators (``function-after[...]``) and the
    member of a union that failed (a union reports one error per member: the field is named once)."""
    parts = tuple(x for x in loc if not str(x).startswith("function-"))
    if parts and isinstance(parts[-1], str) and _UNION_MEMBER.fullmatch(parts[-1]):
        parts = parts[:-1]
    return parts


def _dotted(path: tuple) -> str:
    """``contact.friction``, ``mixed[0].friction``: a location as the messages name it."""
    return "".join(f"[{x}]" if isinstance(x, int) else (f".{x}" if i else str(x)) for i, x in enumerate(path))


def _node_at(path: tuple, root: Any) -> Any:
    """The type at ``path`` in the schema ``root`` (a section's model, a field's annotation, a table of
    [materials] or [[mixed]]), or None where the path leads nowhere."""
    node: Any = root
    for part in path:
        node = _unwrap(node)
        if isinstance(node, type) and issubclass(node, BaseModel):
            info = node.model_fields.get(part) if isinstance(part, str) else None
            if info is None:
                return None
            node = info.annotation
        elif get_origin(node) is dict:
            node = get_args(node)[1]
        elif get_origin(node) is list:
            node = get_args(node)[0]
        else:
            return None
    return _unwrap(node)


def _unwrap(node: Any) -> Any:
    """``X`` of ``X | None`` and of ``Annotated[X, ...]`` (a section or a container: what :func:`_node_at`
    steps into)."""
    while True:
        if get_origin(node) is Annotated:
            node = get_args(node)[0]
            continue
        args = [a for a in get_args(node) if a is not type(None)]
        if get_origin(node) in (Union, UnionType) and len(args) == 1:
            node = args[0]
            continue
        return node


def _field_types(path: tuple, root: Any) -> tuple[set, list, list]:
    """What the field at ``path`` accepts: its scalar types, its literal choices and its bounds (the
    ``gt``/``ge``/``lt``/``le`` of its annotation, of a list's element for an element's path)."""
    import annotated_types as at
    from pydantic.fields import FieldInfo

    if not path:
        return set(), [], []
    *parent, name = path
    info = None
    model = _node_at(tuple(parent), root)
    if isinstance(model, type) and issubclass(model, BaseModel) and isinstance(name, str):
        info = model.model_fields.get(name)
    elif isinstance(name, int) and len(parent) >= 1:  # an element of a list field
        return _field_types(tuple(parent), root)
    if info is None:
        return set(), [], []
    types: set = set()
    choices: list = []
    bounds: list = []

    def visit(obj):
        if isinstance(obj, FieldInfo):
            for m in obj.metadata:
                visit(m)
        elif isinstance(obj, (at.Gt, at.Ge, at.Lt, at.Le)):
            bounds.append(obj)
        elif get_origin(obj) is Literal:
            choices.extend(get_args(obj))
        elif obj in (float, int, str, bool):
            types.add(obj)
        else:
            for a in get_args(obj):
                visit(a)

    visit(info.annotation)
    for m in info.metadata:
        visit(m)
    return types, choices, bounds


def _not_finite(value: float) -> str:
    return "not a number (NaN)" if math.isnan(value) else f"not finite ({value!r})"


def _finite_needed(path: tuple, value: float, root: Any) -> str | None:
    """``field = nan: not a number (NaN); give a finite number > 0`` for a NaN or an infinity given to a
    numeric field, with the field's bounds; None for a field that takes no number."""
    types, choices, bounds = _field_types(path, root)
    if not types & {float, int}:
        return None
    what = "a finite number" if float in types else "an integer"
    limits = []
    for b in bounds:
        for attr, sign in (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")):
            if hasattr(b, attr):
                limits.append(f"{sign} {getattr(b, attr)!r}")
    text = what + (" " + " and ".join(limits) if limits else "")
    if choices:
        text += " (or " + " or ".join(repr(c) for c in choices) + ")"
    return f"{_dotted(path)} = {value!r}: {_not_finite(value)}; give {text}"


def _unknown_key(path: tuple, root: Any) -> str:
    """``contact.fricton: unknown key; did you mean contact.friction? (keys of [contact]: ...)``: the
    allowed names beside the mistyped one, the closest first (difflib), else the sections holding a key of
    that name."""
    import difflib

    *parent, name = path
    parent = tuple(parent)
    loc = _dotted(path)
    model = _node_at(parent, root)
    if not (isinstance(model, type) and issubclass(model, BaseModel)):
        return f"{loc}: unknown key (not a chuteflow setting)"
    allowed = list(model.model_fields)
    prefix = _dotted(parent) + "." if parent else ""
    close = [prefix + k for k in difflib.get_close_matches(str(name), allowed, n=3, cutoff=0.6)]
    if not close:  # a key of another section (contact.angle: chute.angle), or a key outside its table
        close = [f"{s}.{name}" for s, info in root.model_fields.items()
                 if isinstance(_unwrap(info.annotation), type) and issubclass(_unwrap(info.annotation), BaseModel)
                 and str(name) in _unwrap(info.annotation).model_fields]
    table = f"[[{_dotted(parent[:-1])}]]" if parent and isinstance(parent[-1], int) else f"[{_dotted(parent)}]"
    where = "sections" if not parent else f"keys of {table}"
    what = "unknown key (not a section)" if not parent else "unknown key"
    hint = f"; did you mean {' or '.join(close)}?" if close else ""
    return f"{loc}: {what}{hint} ({where}: {', '.join(allowed)})"


def format_validation_error(exc: ValidationError, root: Any) -> str:
    """One line per problem: ``field = value: what is allowed``."""
    lines = []
    errors = exc.errors()
    # a NaN or an infinity fails a bound first ("less than 90"): say it is not finite, once per field (a
    # union reports it once per member)
    finite: dict[tuple, str | None] = {}
    for err in errors:
        value, loc = err.get("input"), _clean_loc(err["loc"])
        if isinstance(value, float) and not math.isfinite(value) and loc not in finite:
            finite[loc] = _finite_needed(loc, value, root)
    for err in errors:
        path = _clean_loc(err["loc"])
        if finite.get(path):
            lines.append(finite[path])
            continue
        loc = _dotted(path)
        msg = err["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
            # a message that names its field(s) itself, or one of a whole-config check (no field to name)
            if " = " in msg.split(":")[0] or not path:
                lines.append(msg)
                continue
        if err["type"] == "extra_forbidden":
            lines.append(_unknown_key(path, root))
            continue
        value = err.get("input")
        lines.append(f"{loc} = {value!r}: {msg[0].lower() + msg[1:]}")
    seen: list[str] = []
    for line in lines:
        if line not in seen:
            seen.append(line)
    return "; ".join(seen)
