"""``excahyd info MODEL``: what a machine is made of, as plain text.

``describe(model)`` lists the MuJoCo model (file, timestep, integrator, sizes), the circuit's
elements grouped by type with every parameter (value, unit from the engine's parameter table,
and its source: the note the netlist's comments give for it, with its mark [S] sourced,
[D] derived or [E] estimate, else ``netlist`` or ``default``), the actuator bindings and the
signals with their units.

Notes are read from the comments the way the shipped netlists write them: a comment block
before one or more statements (a blank statement ends it), items of the form
``#   name=value unit [mark] text`` with continuation lines indented further, prose
paragraphs (``# Friction [S] ...: Fpre=20 N, Kbrk=1.2``), bare mentions
(``# Lmin [D]: ...``, ``# Bore/rod/stroke [E]``) and per-element items (``#   G1, G2: ...``).
"""

from __future__ import annotations

import math
import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import mujoco

from .circuit import Circuit
from .machine import (
    PLUGIN,
    actuator_elements,
    circuit,
    instances,
    model_path,
    netlist,
    section_drives,
)
from .models import model_names
from .netlistdoc import ElementType, Param, element_types

WIDTH = 100  # target line width of the report

__all__ = ["Note", "actuator_elements", "describe", "drives", "parameter_notes",
           "resolve_model"]


# ---- model resolution ------------------------------------------------------------------------
def _shipped() -> list[str]:
    return model_names()


def resolve_model(model_arg: str | Path) -> tuple[Path, mujoco.MjModel]:
    """The MJCF file and compiled model for a shipped model name or an MJCF path.

    Raises FileNotFoundError (unknown name, missing file) or ValueError (a file MuJoCo cannot
    load, or a model without an excahyd plugin instance), with a one-line message naming the
    file.
    """
    arg = str(model_arg)
    path = Path(arg)
    shipped = _shipped()
    if arg in shipped:
        path = model_path(arg)
    elif not path.is_file():
        if path.exists():
            raise ValueError(f"{path}: is a directory, not an MJCF file")
        if path.suffix or "/" in arg or "\\" in arg:
            raise FileNotFoundError(f"{path}: no such file")
        raise FileNotFoundError(f"unknown model {arg!r}: not a shipped model "
                                f"({', '.join(shipped)}) nor an MJCF file")
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as e:
        lines = [s.strip() for s in str(e).splitlines() if s.strip()]
        msg = "; ".join(lines[:2]) if lines else "MuJoCo cannot load it"
        raise ValueError(f"{path}: {msg}") from None
    if not instances(model):
        raise ValueError(f"{path}: no {PLUGIN} plugin instance (not an excahyd machine)")
    return path, model


# ---- notes from the netlist's comments -------------------------------------------------------
_NAME = r"[A-Za-z_]\w*"
_MARK = re.compile(r"\[(?:S|D|E)(?:[\s,][^\]]*)?\]")
_SENTENCE = re.compile(r"\.\s+(?=[A-Za-z(\[\"'])")
_ASSIGN = re.compile(rf"(?<![\w.=/])(?:(?P<qual>{_NAME})\.)?"
                     rf"(?P<names>{_NAME}(?:/\w+)*(?:={_NAME}(?:/\w+)*)*)"
                     r"=(?P<val>\[[^\]]*\]|[^\s,;()]*)")
_BARE = re.compile(rf"(?<![-\w.=/])(?P<names>{_NAME}(?:/{_NAME})*)(?![\w=/]|\.\w)")
_ELEMENT_ITEM = re.compile(rf"^(?P<names>{_NAME}(?:\s*(?:,|/|\band\b)\s*{_NAME})*)\s*:\s*"
                           r"(?P<rest>.*)$")
_SPLIT = re.compile(r";[ \t]*(?:\r?\n)?|\r?\n")
_UNITS = ("kg/m^3", "m^3/(s Pa)", "m^3/rev", "m^3/s", "m^2/s", "m^3", "m^2", "rad/s", "m/s",
          "N m s/rad", "N m/rad", "N s/m", "N/Pa", "N m", "MPa", "Pa", "kg", "W", "J", "N",
          "s", "m")
_NOTE_MAX = 240  # characters of a note shown
_ELEMENTS_LEGEND = (
    "elements, by type (value: as in the netlist, or the engine's default; unit: the element "
    "library's; source: the note in the netlist's comments, [S] sourced, [D] derived, "
    "[E] estimate, 'as X' when it is element X's note, else 'netlist' or 'default')")
_ACTUATORS_LEGEND = (
    "actuators (ctrl = spool command, -1..1, of the section that names the actuator with "
    "drive=; positive extends the cylinder or turns the motor positively about its joint axis)")
_CONNECT = {"and", "at", "or", "&", "+"}  # words that may join two mentions sharing a note


@dataclass(frozen=True)
class Note:
    """What the netlist's comments say about one parameter."""

    mark: str | None  # "[S]", "[D from E]", "[S, seed 1]", ... or None when unmarked
    text: str         # the rest of the note, without the mark
    rank: tuple[int, int] = (0, 0)  # lower is better: (kind of mention, unmarked)

    def render(self) -> str:
        """The note as shown in the source column."""
        return f"{self.mark} {self.text}".strip() if self.mark else self.text


@dataclass
class _Item:
    indent: int
    parts: list[str]

    @property
    def text(self) -> str:
        return re.sub(r"\s+", " ", " ".join(self.parts)).strip()


@dataclass
class _Block:
    lines: list[tuple[int, str]] = field(default_factory=list)
    elements: list[str] = field(default_factory=list)


def _pieces(raw: str) -> list[str]:
    """The netlist split at statement ends (``;`` and newlines), tables kept whole."""
    out: list[str] = []
    buf: str | None = None
    for p in _SPLIT.split(raw):
        if buf is not None:
            buf += " " + p
            if buf.count("[") <= buf.count("]"):
                out.append(buf)
                buf = None
            continue
        code = p.split("#", 1)[0]
        if code.count("[") > code.count("]"):
            buf = p
            continue
        out.append(p)
    if buf is not None:
        out.append(buf)
    return out


def _blocks(raw: str) -> list[_Block]:
    """Comment blocks with the statements (element names) each one precedes."""
    blocks: list[_Block] = []
    block: _Block | None = None
    prev = ""
    for piece in _pieces(raw):
        s = piece.strip()
        if not s:
            block, prev = None, "blank"
            continue
        if s.startswith("#"):
            if prev != "comment":
                block = _Block()
                blocks.append(block)
            body = s[1:].rstrip()
            assert block is not None
            block.lines.append((len(body) - len(body.lstrip(" ")), body.strip()))
            prev = "comment"
            continue
        tokens = s.split("#", 1)[0].split()
        prev = "statement"
        if not tokens or tokens[0] == "excahyd" or block is None:
            continue
        name = tokens[0] if tokens[0] in ("fluid", "solver") else (
            tokens[1] if len(tokens) > 1 else tokens[0])
        block.elements.append(name)
    return [b for b in blocks if b.elements]


_ITEM_START = re.compile(rf"^(?:(?:{_NAME}\.)?{_NAME}(?:/\w+)*=|{_NAME}(?:\s*,\s*{_NAME})*\s*:)")


def _items(lines: Sequence[tuple[int, str]]) -> list[_Item]:
    """A block's lines grouped into items: a line and its further-indented continuations, or
    a paragraph of lines indented by one space (with a hanging indent when its next line is
    no item of its own, ``name=...`` or ``NAMES: ...``). Rules (---- or ====) and empty lines
    end items."""
    items: list[_Item] = []
    cur: _Item | None = None
    hang = 0  # indent of a paragraph's hanging continuation lines
    for indent, text in lines:
        if not text or re.match(r"^[-=]{3,}", text):
            cur, hang = None, 0
            continue
        if cur is not None and cur.indent <= 1:
            if indent <= 1 or (hang and indent >= hang):
                cur.parts.append(text)
                continue
            if not hang and not cur.parts[-1].endswith(":") and not _ITEM_START.match(text):
                hang = indent
                cur.parts.append(text)
                continue
        elif cur is not None and (indent > cur.indent or (
                indent == cur.indent and re.search(r"(?:[,(+=]|\band|\bor)$", cur.parts[-1]))):
            cur.parts.append(text)
            continue
        cur, hang = _Item(indent, [text]), 0
        items.append(cur)
    return items


def _sentence_end(text: str, start: int, stop: int) -> int:
    """End of the sentence that runs at ``start``, at most ``stop``."""
    for m in _SENTENCE.finditer(text, start):
        return min(m.start() + 1, stop)
    return stop


def _sentence_start(text: str, pos: int) -> int:
    """Start of the sentence that holds ``pos``."""
    start = 0
    for m in _SENTENCE.finditer(text):
        if m.end() > pos:
            break
        start = m.end()
    return start


def _strip_unit(text: str, unit: str) -> str:
    s = text.strip()
    cands = sorted({unit, unit.replace("*", " "), *_UNITS}, key=len, reverse=True)
    for u in cands:
        if u and u != "-" and s.startswith(u) and (len(s) == len(u) or s[len(u)] in " ,.:;"):
            s = s[len(u):]
            break
    return s.strip(" ,:;")


def _balance(text: str) -> str:
    """Drop the parentheses that have no partner in the text (a note cut out of a sentence)."""
    chars = list(text)
    opens: list[int] = []
    for i, ch in enumerate(chars):
        if ch == "(":
            opens.append(i)
        elif ch == ")":
            if opens:
                opens.pop()
            else:
                chars[i] = ""
    for i in opens:
        chars[i] = ""
    return "".join(chars)


def _clean(text: str) -> str:
    s = re.sub(r"\s+", " ", _balance(text.replace("`", ""))).strip(" ,:;")
    s = s.removesuffix("->").removeprefix("->").strip(" ,:;")
    return s[:-1].rstrip() if s.endswith(".") else s


def _compose(*parts: str) -> str:
    text = " - ".join(c for c in (_clean(p) for p in parts) if c)
    if len(text) > _NOTE_MAX:
        text = text[:_NOTE_MAX].rsplit(" ", 1)[0] + " ..."
    return text


@dataclass
class _Ref:
    start: int
    end: int
    kind: str               # "assign" or "bare"
    names: list[str]
    qual: str | None = None
    value: str = ""
    colon: bool = False
    mark: re.Match[str] | None = None


class _Notes:
    """Collects the best note for each (element, parameter) of one circuit."""

    def __init__(self, c: Circuit, types: dict[str, ElementType]):
        self.c = c
        self.types = types
        self.notes: dict[tuple[str, str], Note] = {}
        units = {p.unit for t in types.values() for p in t.params} | set(_UNITS)
        self.unit_words = {w for u in units for w in u.replace("*", " ").split()}

    def params(self, element: str) -> dict[str, Param]:
        t = self.types[_etype(self.c, element)]
        return {p.name: p for p in t.params}

    def add(self, element: str, name: str, note: Note) -> None:
        key = (element, name)
        old = self.notes.get(key)
        if old is None or note.rank < old.rank:
            self.notes[key] = note

    def _value_ok(self, element: str, name: str, value: str) -> bool:
        """False when the note states a number that is not the parameter's value (the note
        is about another element or another setting, e.g. 'override KP1.pcrack=16.5e6')."""
        try:
            v = float(value)
        except ValueError:
            return True
        try:
            actual = _param_value(self.c, element, name, self.params(element)[name])
        except KeyError:
            return True
        return actual is None or math.isclose(v, actual, rel_tol=1e-6, abs_tol=1e-300)

    def _expand(self, names: str, known: set[str]) -> list[str]:
        out = []
        for chain in names.split("="):
            parts = chain.split("/")
            first = parts[0]
            out.append(first)
            prefix = first.rsplit("_", 1)[0] + "_" if "_" in first else ""
            for alt in parts[1:]:
                out.append(alt if alt in known or not prefix else prefix + alt)
        return [n for n in out if n in known]

    def _bare_names(self, token: str, lookup: dict[str, str]) -> list[str]:
        out = []
        for alt in token.split("/"):
            low = alt.lower()
            hit = lookup.get(low) or (lookup.get(low[:-1]) if low.endswith("s") else None)
            if hit and len(alt) >= 2:
                out.append(hit)
        return out

    def scan(self, block: _Block) -> None:
        elements = [e for e in block.elements if e in self.c.element_names or e in
                    ("fluid", "solver")]
        if not elements:
            return
        known = {n for e in elements for n in self.params(e)}
        lookup = {n.lower(): n for e in elements for n, p in self.params(e).items()
                  if p.kind not in ("port", "sensed node")}
        for item in _items(block.lines):
            self._scan_item(item.text, elements, known, lookup)

    def _targets(self, names: Sequence[str], elements: Sequence[str],
                 qual: str | None) -> list[tuple[str, str]]:
        out = []
        for e in elements:
            if qual is not None and not e.startswith(qual):
                continue
            ps = self.params(e)
            out.extend((e, n) for n in names if n in ps)
        return out

    def _scan_item(self, text: str, elements: Sequence[str], known: set[str],
                   lookup: dict[str, str]) -> None:
        refs: list[_Ref] = []
        for m in _ASSIGN.finditer(text):
            names = self._expand(m.group("names"), known)
            if not names:
                continue
            val = m.group("val").rstrip(":.")
            qual = m.group("qual")
            if qual is not None and qual not in elements:
                continue  # a note about an element of another block
            if qual is None:  # "NC area=...": a prefix of some of the block's elements
                before = re.search(r"(?<![\w.])(\w+)\s+$", text[:m.start()])
                if before and before.group(1) not in known and len(before.group(1)) >= 2 and \
                        any(e.startswith(before.group(1)) for e in elements):
                    qual = before.group(1)
            refs.append(_Ref(m.start(), m.start("val") + len(val), "assign", names, qual, val))
        spans = [(r.start, r.end) for r in refs]
        for m in _BARE.finditer(text):
            if any(a <= m.start() < b for a, b in spans):
                continue
            names = self._bare_names(m.group("names"), lookup)
            if not names:
                continue
            rest = text[m.end():]
            colon = rest.lstrip().startswith(":")
            if colon:
                mark = _MARK.search(text, m.end(), _sentence_end(text, m.end(), len(text)))
            else:
                w = re.match(r"(?:\s+[^\s\[]+){0,2}?\s*(?=\[)", rest)
                mark = _MARK.match(text, m.end() + w.end()) if w else None
            if mark is not None:
                refs.append(_Ref(m.start(), m.end(), "bare", names, None, "", colon, mark))
        refs.sort(key=lambda r: r.start)
        kept: list[_Ref] = []
        for r in refs:  # a bare mention opens its sentence or follows a mention it joins
            if r.kind == "bare":
                s0 = _sentence_start(text, r.start)
                opens = not _clean(text[s0:r.start])
                follows = bool(kept) and kept[-1].end >= s0 and \
                    self._joins(text[kept[-1].end:r.start])
                if not (opens or follows):
                    continue
            kept.append(r)
        self._groups(text, kept, elements)
        self._element_item(text, elements)

    def _joins(self, gap: str) -> bool:
        """Whether two mentions share one note: only units, numbers and 'and' between."""
        if _MARK.search(gap) or _SENTENCE.search(gap + " x") or any(ch in gap for ch in ":()"):
            return False
        words = [w for w in gap.replace(",", " ").split() if w]
        return len(words) <= 4 and all(w in _CONNECT or w in self.unit_words
                                       or re.fullmatch(r"[-+]?[\d.]+(?:e[-+]?\d+)?", w)
                                       for w in words)

    def _lead(self, text: str, refs: Sequence[_Ref], first: _Ref) -> str:
        """The words that open the sentence of a mention (``Dead volumes with ports VdA=...``),
        when no other mention comes before it in that sentence."""
        s0 = _sentence_start(text, first.start)
        if any(s0 <= r.start < first.start for r in refs):
            return ""
        starts = [s0] + [m.end() for m in _MARK.finditer(text, s0, first.start)]
        lead = text[max(starts):first.start].strip()
        if first.qual and lead.endswith(first.qual):
            lead = lead[:-len(first.qual)]
        lead = _clean(lead)
        return lead if len(lead.split()) >= 2 else ""

    def _groups(self, text: str, refs: list[_Ref], elements: Sequence[str]) -> None:
        groups: list[list[_Ref]] = []
        for r in refs:
            if groups and self._joins(text[groups[-1][-1].end:r.start]):
                groups[-1].append(r)
            else:
                groups.append([r])
        for g in groups:
            first, last = g[0], g[-1]
            k = refs.index(last)
            stop = refs[k + 1].start if k + 1 < len(refs) else len(text)
            region = text[last.end:_sentence_end(text, last.end, stop)]
            tg = self._targets(last.names, elements, last.qual)
            unit = self.params(tg[0][0])[tg[0][1]].unit if tg else ""
            lead = self._lead(text, refs, first)
            mark = _MARK.search(region)
            if mark:
                pre = _strip_unit(region[:mark.start()], unit)
                note = Note(mark.group(0), _compose(lead, pre, region[mark.end():]))
            else:
                desc = _strip_unit(region, unit)
                s0 = _sentence_start(text, first.start)
                f0 = min((r.start for r in refs if r.start >= s0), default=first.start)
                marks = list(_MARK.finditer(text, s0, f0))
                if marks:
                    m = marks[-1]
                    note = Note(m.group(0), _compose(text[s0:m.start()], text[m.end():f0],
                                                      desc))
                elif _clean(desc):
                    note = Note(None, _compose(lead, desc))
                else:
                    continue
            for r in g:
                rank = (0 if r.kind == "assign" else 1, 0 if note.mark else 1)
                for e, n in self._targets(r.names, elements, r.qual):
                    if self._value_ok(e, n, r.value):
                        self.add(e, n, replace(note, rank=rank))

    def _element_item(self, text: str, elements: Sequence[str]) -> None:
        m = _ELEMENT_ITEM.match(text)
        if not m:
            return
        names = re.split(r"\s*(?:,|/|\band\b)\s*", m.group("names"))
        if not names or not all(n in elements for n in names):
            return
        rest = m.group("rest")
        mark = _MARK.search(rest)
        if mark:
            note = Note(mark.group(0), _compose(rest[:mark.start()], rest[mark.end():]), (2, 0))
        else:
            note = Note(None, _compose(rest), (2, 1))
        for e in names:
            given = _given(self.c).get(e, {})
            for n, p in self.params(e).items():
                if n in given and p.kind not in ("port", "sensed node"):
                    self.add(e, n, note)


def parameter_notes(c: Circuit, raw: str) -> dict[tuple[str, str], Note]:
    """The note for each (element, parameter) that the netlist text ``raw`` comments on."""
    notes = _Notes(c, {t.name: t for t in element_types()})
    for block in _blocks(raw):
        notes.scan(block)
    return notes.notes


# ---- values ----------------------------------------------------------------------------------
def _etype(c: Circuit, element: str) -> str:
    return element if element in ("fluid", "solver") else c.element_type(element)


_GIVEN: dict[str, dict[str, dict[str, str]]] = {}


def _given(c: Circuit) -> dict[str, dict[str, str]]:
    """The parameters each statement of the normalised netlist sets, as written."""
    text = c.netlist
    got = _GIVEN.get(text)
    if got is None:
        got = {}
        for line in text.splitlines():
            tokens = line.split()
            if not tokens or tokens[0] == "excahyd":
                continue
            name = tokens[0] if tokens[0] in ("fluid", "solver") else tokens[1]
            got[name] = dict(re.findall(r"(\w+)=(\[[^\]]*\]|\S+)", line))
        _GIVEN[text] = got
    return got


def _param_value(c: Circuit, element: str, name: str, p: Param) -> float | None:
    """The number the engine uses (defaults included), None for non-numbers."""
    if p.kind != "number":
        return None
    if element in c.element_names:
        try:
            return c.param(element, name)
        except KeyError:
            pass
    given = _given(c).get(element, {}).get(name)
    return float(given) if given is not None else p.default


def _num(x: float) -> str:
    return "inf" if math.isinf(x) and x > 0 else "-inf" if math.isinf(x) else f"{x:g}"


# ---- report ----------------------------------------------------------------------------------
def _wrap(prefix: str, text: str, width: int = WIDTH) -> list[str]:
    """``prefix`` then ``text`` wrapped so that continuation lines align under the text."""
    avail = max(width - len(prefix), 36)
    lines = textwrap.wrap(text, avail, break_long_words=False, break_on_hyphens=False) or [""]
    pad = " " * len(prefix)
    return [prefix + lines[0]] + [pad + s for s in lines[1:]]


def _first_sentence(doc: str, limit: int = 70) -> str:
    doc = doc.replace("`", "")
    m = re.search(r"\.\s+(?=[A-Z])|:\s|\.$", doc)
    s = doc[:m.start()] if m else doc
    return s if len(s) <= limit else s[:limit].rsplit(" ", 1)[0] + " ..."


def _model_lines(path: Path, m: mujoco.MjModel) -> list[str]:
    name = m.names.split(b"\0", 1)[0].decode() or path.stem
    integ = mujoco.mjtIntegrator(m.opt.integrator).name.removeprefix("mjINT_").lower()
    keys = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_KEY, k) or f"#{k}" for k in range(m.nkey)]
    lines = [f"model {name}", f"  file        {path}",
             f"  timestep    {m.opt.timestep:g} s, integrator {integ}",
             (f"  bodies      {m.nbody - 1} (and the world), joints {m.njnt}, "
              f"dof {m.nv}, geoms {m.ngeom}"),
             (f"  actuators   {m.nu}, tendons {m.ntendon}, equality constraints {m.neq}, "
              f"sensors {m.nsensor}")]
    lines += _wrap("  keyframes   ", f"{m.nkey}" + (f": {', '.join(keys)}" if keys else ""))
    return lines


def _rows(etype: ElementType, element: str, given: dict[str, str],
          notes: dict[tuple[str, str], Note]) -> list[tuple[str, str, str, Note | str]]:
    """(parameter, value, unit, source) of an element's parameters other than its nodes."""
    rows = []
    for p in etype.params:
        if p.kind in ("port", "sensed node") and p.name in given:
            continue
        default = p.name not in given
        if not default:
            value = given[p.name]
        elif p.kind == "number":
            value = _num(p.default) + " (default)"
        else:
            value = "none (default)"
        note = notes.get((element, p.name))
        rows.append((p.name, value, p.unit or "-",
                     note if note else ("default" if default else "netlist")))
    return rows


def _circuit_lines(c: Circuit, raw: str) -> list[str]:
    types = {t.name: t for t in element_types()}
    given = _given(c)
    notes = parameter_notes(c, raw)
    by_type: dict[str, list[str]] = {}
    for e in c.element_names:
        by_type.setdefault(_etype(c, e), []).append(e)
    for t in ("fluid", "solver"):
        by_type.setdefault(t, [t])
    lines = ["", *_wrap("", _ELEMENTS_LEGEND)]
    for tname, t in types.items():
        members = by_type.get(tname)
        if not members or not t.params:
            continue
        rows = {e: _rows(t, e, given.get(e, {}), notes) for e in members}
        flat = [r for rs in rows.values() for r in rs]
        if not flat:
            flat = [("", "", "", "")]
        wn = max(len(r[0]) for r in flat)
        wv = min(max(len(r[1]) for r in flat), 24)
        wu = max(len(r[2]) for r in flat)
        lines.append("")
        lines += _wrap(f"{tname} ({len(members)})  ", _first_sentence(t.doc))
        first_with: dict[tuple[str, str], str] = {}  # (parameter, note) -> first element
        for e in members:
            g = given.get(e, {})
            ports = [f"{p.name}={g[p.name]}" + (" (sensed)" if p.kind == "sensed node" else "")
                     for p in t.params if p.kind in ("port", "sensed node") and p.name in g]
            head = f"  {e}" + ("  (no statement: engine defaults)"
                               if e not in c.element_names else "")
            lines += _wrap(head + "  ", "  ".join(ports)) if ports else [head]
            for name, value, unit, src in rows[e]:
                if isinstance(src, Note):
                    text = src.render()
                    owner = first_with.setdefault((name, text), e)
                    if owner != e and len(text) > 24:
                        text = f"{src.mark} as {owner}" if src.mark else f"as {owner}"
                else:
                    text = src
                if len(value) > wv:
                    lines.append(f"    {name:<{wn}}  {value}")
                    lines += _wrap(f"    {'':<{wn}}  {'':<{wv}}  {unit:<{wu}}  ", text)
                else:
                    lines += _wrap(f"    {name:<{wn}}  {value:<{wv}}  {unit:<{wu}}  ", text)
    return lines


def drives(c: Circuit) -> dict[str, str]:
    """Actuator element (cylinder or motor) -> the valve section whose ``drive=`` names it."""
    return {act: sec for sec, act in section_drives(c).items()}


def _binding_lines(m: mujoco.MjModel, inst: int, c: Circuit) -> list[str]:
    given = _given(c)
    driven = drives(c)
    actuators = [e for e in c.element_names if _etype(c, e) in ("cylinder", "motor")]
    lines = ["", *_wrap("", _ACTUATORS_LEGEND)]
    bound: set[str] = set()
    for a, elem in actuator_elements(m, inst, c).items():
        aname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}"
        etype = _etype(c, elem) if elem else "?"
        lines.append(f"  {aname} -> {etype} {elem}" if elem else f"  {aname} -> (no element)")
        if elem:
            bound.add(elem)
        lines += _wrap("      ", _transmission(m, a, c, elem))
        if elem is None:
            continue
        sec = driven.get(elem)
        if sec is not None:
            text = f"ctrl drives section {sec} (drive={elem})"
        else:
            text = f"ctrl ignored: no section has drive={elem}"
            nodes = (given[elem].get("A"), given[elem].get("B"))
            twins = [e for e in actuators if e != elem and
                     (given[e].get("A"), given[e].get("B")) == nodes]
            if twins:
                t = twins[0]
                by = f", driven by {driven[t]}" if t in driven else ""
                text += f" (shares nodes {nodes[0]}, {nodes[1]} with {t}{by})"
        if etype == "motor" and "spool" in given[elem] and float(given[elem].get("brake", 0)):
            text += f"; parking brake released by {given[elem]['spool']}"
        lines += _wrap("      ", text)
    for e in actuators:
        if e not in bound:
            lines.append(f"  {e}: no MuJoCo actuator binds it")
    return lines


def _transmission(m: mujoco.MjModel, a: int, c: Circuit, elem: str | None) -> str:
    trn = m.actuator_trntype[a]
    tid = int(m.actuator_trnid[a, 0])
    gear = float(m.actuator_gear[a, 0])
    if trn == mujoco.mjtTrn.mjTRN_TENDON:
        tname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_TENDON, tid) or f"#{tid}"
        sites = []
        for k in range(m.tendon_adr[tid], m.tendon_adr[tid] + m.tendon_num[tid]):
            if m.wrap_type[k] == mujoco.mjtWrap.mjWRAP_SITE:
                sites.append(mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SITE,
                                               m.wrap_objid[k]) or "?")
        text = f"tendon {tname}, sites {' -> '.join(sites)}"
        if m.tendon_limited[tid]:
            lo, hi = m.tendon_range[tid]
            text += f", limits {lo:g}..{hi:g} m"
        if elem and _etype(c, elem) == "cylinder":
            text += f" (x = length - Lmin, Lmin {c.param(elem, 'Lmin'):g} m)"
    elif trn == mujoco.mjtTrn.mjTRN_JOINT:
        jname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, tid) or f"#{tid}"
        jtype = mujoco.mjtJoint(m.jnt_type[tid]).name.removeprefix("mjJNT_").lower()
        text = f"joint {jname} ({jtype}), actuator gear {gear:g}"
        if elem and _etype(c, elem) == "motor":
            text += (f", motor gear {c.param(elem, 'gear'):g} (motor speed = "
                     f"{c.param(elem, 'gear'):g} x joint speed)")
        return text
    else:
        text = f"transmission {mujoco.mjtTrn(trn).name.removeprefix('mjTRN_').lower()}"
    if gear != 1.0:
        text += f", actuator gear {gear:g}"
    return text


def _grouped(c: Circuit, names: Sequence[str], units: Sequence[str]) -> list[str]:
    """Names ``element.quantity`` grouped: elements of one type with the same quantities
    share a line."""
    per: dict[str, list[tuple[str, str]]] = {}
    for n, u in zip(names, units):
        e, _, q = n.partition(".")
        per.setdefault(e, []).append((q, u))
    groups: dict[tuple[str, tuple[tuple[str, str], ...]], list[str]] = {}
    for e, qs in per.items():
        t = "node" if e in c.node_names and _etype(c, e) != "tank" else (
            "solver" if e == "solver" else _etype(c, e) if e in c.element_names else "?")
        groups.setdefault((t, tuple(qs)), []).append(e)
    lines = []
    for (t, qs), members in groups.items():
        lines += _wrap(f"  {t} ", f"{' '.join(members)}: "
                       + ", ".join(f".{q} [{u}]" for q, u in qs))
    return lines


def _signal_lines(m: mujoco.MjModel, inst: int, c: Circuit) -> list[str]:
    lines = ["", (f"signals ({len(c.signal_names)}, SI units, named <element>.<quantity>; "
                  "excahyd.read_signals order)")]
    lines += _grouped(c, c.signal_names, c.signal_units)
    sensors = [s for s in range(m.nsensor) if m.sensor_plugin[s] == inst]
    for s in sensors:
        sname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, s) or f"#{s}"
        adr, dim = int(m.sensor_adr[s]), int(m.sensor_dim[s])
        lines.append(f"  plugin sensor {sname}: sensordata[{adr}:{adr + dim}], the signals "
                     "in this order at the start of each step")
    lines += ["", (f"inputs ({len(c.input_names)}, set by the plugin from ctrl and the "
                   "joints, or by a scenario)")]
    lines += _grouped(c, c.input_names, c.input_units)
    return lines


def describe(model_arg: str | Path) -> str:
    """The report of ``excahyd info MODEL``: a shipped model name or an MJCF path."""
    path, m = resolve_model(model_arg)
    out = _model_lines(path, m)
    for inst in instances(m):
        c = circuit(m, inst)
        iname = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_PLUGIN, inst) or f"#{inst}"
        nstate = c.state.size
        out += ["", f"plugin instance {iname} ({PLUGIN})",
                *_wrap("  ", f"{len(c.element_names)} elements, {len(c.node_names)} nodes "
                       f"(tanks included), {len(c.signal_names)} signals, "
                       f"{len(c.input_names)} inputs, a state of {nstate} numbers")]
        out += _circuit_lines(c, netlist(m, inst))
        out += _binding_lines(m, inst, c)
        out += _signal_lines(m, inst, c)
    return "\n".join(out) + "\n"
