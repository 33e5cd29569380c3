"""Helpers shared by the peer scripts."""


def idl_sections(text):
    """The IDL documents of a ros2idl schema (separated by a line of '=' and an IDL: line)."""
    parts, current = [], []
    for line in text.splitlines():
        if line.strip() and set(line.strip()) == {'='}:
            parts.append('\n'.join(current))
            current = []
        elif not line.startswith('IDL:'):
            current.append(line)
    parts.append('\n'.join(current))
    return [p for p in parts if p.strip()]
