"""Names that become folder names (a scenario's ``name``, ``infer --name``)."""
from __future__ import annotations

from typing import Optional

NAME_MAX = 255  # bytes in one path component on common file systems
SUFFIX_ROOM = 16  # room left for a numbered sibling ("-2") and a staging folder's affixes


def check_name(name, what: str = "name") -> Optional[str]:
    """Why ``name`` cannot be one folder name, or None when it can."""
    if not isinstance(name, str) or not name.strip():
        return f"the {what} is empty"
    if name in (".", ".."):
        return f"the {what} {name!r} is not a folder name"
    if "/" in name or "\\" in name or "\0" in name:
        return f"the {what} {name!r} contains a path separator or a NUL character"
    size = len(name.encode("utf-8", "surrogateescape"))
    if size > NAME_MAX - SUFFIX_ROOM:
        return f"the {what} is {size} bytes long; at most {NAME_MAX - SUFFIX_ROOM} fit in a folder name"
    return None
