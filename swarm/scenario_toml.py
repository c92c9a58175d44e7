"""A scenario as commented TOML: every value with its unit and provenance (``swarm show-config``).

The comments are the field descriptions of ``swarm.scenario`` (unit first, then the
provenance tag); an optional value that is not set is listed as a comment, so the
file shows every knob. Written with tomlkit, which keeps comments when a user edits
the file programmatically; any TOML reader loads it back to the same scenario.
"""

from __future__ import annotations

from typing import Any

import tomlkit
from pydantic import BaseModel

from swarm.scenario import Scenario, scenario_to_dict

HEADER = (
    "A swarm scenario: every section and value the engine reads (docs/models.md).",
    "Comments give the unit, then the provenance: [seed] the source chapter, [lit] a",
    "publication, [default] chosen here. Edit and run with: swarm run THIS.toml",
)


def _section_model(model: type[BaseModel], name: str) -> type[BaseModel] | None:
    """The pydantic model of field ``name`` (also inside ``X | None`` and ``list[X]``)."""
    ann = model.model_fields[name].annotation
    stack = [ann]
    while stack:
        a = stack.pop()
        if isinstance(a, type) and issubclass(a, BaseModel):
            return a
        stack.extend(getattr(a, "__args__", ()))
    return None


def _table(model: type[BaseModel], values: dict[str, Any]) -> Any:
    table = tomlkit.table()
    for key, field in model.model_fields.items():
        desc = field.description or ""
        if key in values:
            item = tomlkit.item(values[key])    # an Item (a bool read back is a plain bool)
            if desc:
                item.comment(desc)
            table.add(key, item)
        else:
            table.add(tomlkit.comment(f"{key}: not set" + (f" -- {desc}" if desc else "")))
    return table


def scenario_to_commented_toml(s: Scenario) -> str:
    """The full scenario as TOML with a comment (unit, provenance) on every value."""
    data = scenario_to_dict(s)
    doc = tomlkit.document()
    for line in HEADER:
        doc.add(tomlkit.comment(line))
    doc.add(tomlkit.nl())
    for key, field in Scenario.model_fields.items():
        sub = _section_model(Scenario, key)
        value = data.get(key)
        if sub is None:
            doc.add(key, value)
            if field.description:
                doc[key].comment(field.description)
        elif isinstance(value, dict):
            doc.add(key, _table(sub, value))
        elif isinstance(value, list) and value:
            aot = tomlkit.aot()
            for item in value:
                aot.append(_table(sub, item))
            doc.add(key, aot)
        else:
            fields = ", ".join(sub.model_fields)
            form = f"[[{key}]]" if isinstance(field.default, list) else f"[{key}]"
            doc.add(tomlkit.comment(f"{key}: none; add {form} with {fields}"))
    return tomlkit.dumps(doc)
