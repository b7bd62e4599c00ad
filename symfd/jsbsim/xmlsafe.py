"""A safe, line-numbered reader of JSBSim XML files.

JSBSim aircraft files come from others, so they are read as data only:

- a ``<!DOCTYPE ...>`` naming an external DTD, an external or parameter entity, and
  any entity whose value is longer than :data:`MAX_ENTITY_CHARS` or holds markup or
  references are refused: only short literal text entities are expanded (as in the
  package's ``systems/GNCUtilities.xml``), which bounds the expansion;
- nothing is fetched: ``<input>`` elements (JSBSim's network input) are kept as
  plain data and never evaluated; ``file=`` attributes are resolved by
  :func:`resolve_include` only inside the allowed folders;
- every element keeps the line it starts on, so that errors and unsupported
  constructs can be reported as ``file:line``.
"""

from __future__ import annotations

import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path

from symfd.errors import AircraftError

__all__ = ["MAX_XML_BYTES", "Node", "parse_xml", "resolve_include"]

MAX_XML_BYTES = 1 << 23
"""Largest XML file read [bytes] (8 MiB; the largest shipped JSBSim file has about 1 MiB)."""
MAX_ENTITY_CHARS = 32
"""Longest value of an internal text entity [characters]."""


@dataclass(eq=False)
class Node:
    """One XML element: tag, attributes, text, children, and where it is."""

    tag: str
    attrib: dict[str, str]
    file: str
    line: int
    children: list[Node] = field(default_factory=list)
    text: str = ""

    @property
    def where(self) -> str:
        """``file:line`` of the element."""
        return f"{self.file}:{self.line}"

    def find(self, tag: str) -> Node | None:
        """The first child called ``tag``, or None."""
        return next((c for c in self.children if c.tag == tag), None)

    def findall(self, tag: str) -> list[Node]:
        """Every child called ``tag``, in document order."""
        return [c for c in self.children if c.tag == tag]

    def iter(self) -> list[Node]:
        """This element and all its descendants, depth first."""
        out = [self]
        for c in self.children:
            out.extend(c.iter())
        return out

    def number(self) -> float:
        """The text as a number.

        Raises
        ------
        AircraftError
            The text is not a number.
        """
        try:
            return float(self.text.strip())
        except ValueError:
            raise AircraftError(
                f"{self.where}: <{self.tag}>: expected a number, got {self.text.strip()!r}"
            ) from None


def _literal_entity(parameter: int, value: str | None) -> bool:
    """A general internal entity of short literal text (no markup, no references)."""
    return not parameter and value is not None and len(value) <= MAX_ENTITY_CHARS and not any(
        c in value for c in "&<%")


def parse_xml(path: Path) -> Node:
    """The root element of the XML file ``path``, parsed without DTDs or external entities.

    Raises
    ------
    AircraftError
        Missing or too large file, malformed XML, an external DTD or a refused entity.
    """
    if not path.is_file():
        raise AircraftError(f"{path}: no such JSBSim file; expected an existing XML file")
    size = path.stat().st_size
    if size > MAX_XML_BYTES:
        raise AircraftError(f"{path}: expected a JSBSim file of at most {MAX_XML_BYTES} bytes, "
                            f"got {size}")
    data = path.read_bytes()
    name = str(path)
    parser = xml.parsers.expat.ParserCreate()
    stack: list[Node] = []
    roots: list[Node] = []

    def refuse(what: str) -> None:
        raise AircraftError(f"{name}:{parser.CurrentLineNumber}: {what} refused; expected a "
                            "JSBSim file without external DTD or entities")

    def start(tag: str, attrib: dict[str, str]) -> None:
        node = Node(tag, dict(attrib), name, parser.CurrentLineNumber)
        (stack[-1].children if stack else roots).append(node)
        stack.append(node)

    def end(tag: str) -> None:
        stack.pop()

    def chars(text: str) -> None:
        if stack:
            stack[-1].text += text

    parser.StartElementHandler = start
    parser.EndElementHandler = end
    parser.CharacterDataHandler = chars
    parser.StartDoctypeDeclHandler = lambda _, system, public, __: (
        refuse("<!DOCTYPE> with an external DTD") if system or public else None)
    parser.EntityDeclHandler = lambda entity, parameter, value, *_: (
        None if _literal_entity(parameter, value) else refuse(
            f"<!ENTITY {entity}> (only literal text of at most {MAX_ENTITY_CHARS} characters "
            "is expanded)"))
    parser.ExternalEntityRefHandler = lambda *a: refuse("an external entity")
    try:
        parser.Parse(data, True)
    except xml.parsers.expat.ExpatError as exc:
        raise AircraftError(f"{name}: malformed XML: {exc}; expected a well-formed JSBSim file"
                            ) from None
    return roots[0]


def resolve_include(name: str, folders: list[Path], suffix: str, where: str) -> Path:
    """The file ``name`` (``file=`` attribute) inside one of ``folders``.

    The name may not leave its folder (no absolute path, no ``..``); ``suffix``
    (e.g. ``".xml"``) is added when the name has none.

    Raises
    ------
    AircraftError
        The name is not a plain relative name, or no folder holds the file.
    """
    rel = Path(name if Path(name).suffix else name + suffix)
    if rel.is_absolute() or ".." in rel.parts:
        raise AircraftError(f"{where}: file {name!r}: expected a name inside the aircraft's "
                            "folders, got a path leaving them")
    for folder in folders:
        path = (folder / rel).resolve()
        if path.is_file() and path.is_relative_to(folder.resolve()):
            return path
    raise AircraftError(f"{where}: file {name!r}: expected it in one of "
                        f"{[str(f) for f in folders]}, found none")
