"""Malformed netlists are rejected with a NetlistError that tells the user where and why.

The cases live in tests/data/bad_netlists.txt (format documented at its top). Each one is
built from text (source ``<netlist>``) and from a file (``Circuit.from_file``, source = the
path); the message must contain the expected text and name the source and line, the statement
number, the element and the parameter where the case says so. Further tests cover overrides,
missing files, very long names and values, and netlists with thousands of statements.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass
from pathlib import Path

import excahyd
import pytest
from excahyd import Circuit, NetlistError

DATA = Path(__file__).parent / "data" / "bad_netlists.txt"
TEXT_SOURCE = "<netlist>"

# a minimal valid circuit: one pressure node P drained to the tank through O1
GOOD = "excahyd 1\ntank T\nnode P V=1e-3\norifice O1 in=P out=T area=1e-6\n"


@dataclass(frozen=True)
class BadCase:
    """One malformed netlist and what its error message must say."""

    id: str
    expect: str
    text: str
    statement: int | None = None
    element: str | None = None
    param: str | None = None
    line: int | None = None
    xfail: str | None = None


def load_cases(path: Path = DATA) -> list[BadCase]:
    """Parse the case file (format in its header comment)."""
    cases: list[BadCase] = []
    header: str | None = None
    meta: dict[str, str] = {}
    body: list[str] = []
    in_meta = False

    def flush() -> None:
        if header is None:
            return
        if "id" not in meta:
            raise ValueError(f"{path}: case '{header}' has no @id")
        cases.append(BadCase(
            id=meta["id"], expect=header, text="".join(body),
            statement=int(meta["statement"]) if "statement" in meta else None,
            element=meta.get("element"), param=meta.get("param"),
            line=int(meta["line"]) if "line" in meta else None, xfail=meta.get("xfail")))

    for raw in path.read_text().splitlines(keepends=True):
        if raw.startswith("=== expect: "):
            flush()
            header = raw[len("=== expect: "):].rstrip("\n")
            meta, body, in_meta = {}, [], True
            continue
        if header is None:
            continue  # documentation before the first case
        if in_meta and raw.startswith("@"):
            key, _, value = raw[1:].partition(":")
            meta[key.strip()] = value.strip()
            continue
        in_meta = False
        body.append(raw)
    flush()
    return cases


CASES = load_cases()


def _params() -> list[object]:
    out: list[object] = []
    for c in CASES:
        marks = [pytest.mark.xfail(strict=True, reason=f"engine bug: {c.xfail}")] if c.xfail else []
        out.append(pytest.param(c, id=c.id, marks=marks))
    return out


def _word(name: str) -> re.Pattern[str]:
    """`name` as a whole identifier (not part of a longer name)."""
    return re.compile(rf"(?<![A-Za-z0-9_]){re.escape(name)}(?![A-Za-z0-9_])")


def problems(msg: str, case: BadCase, source: str) -> list[str]:
    """What the message lacks that the case requires (empty: the message is fine)."""
    out = []
    if case.expect not in msg:
        out.append(f"does not contain {case.expect!r}")
    where = f"{source}:{case.line}:" if case.line is not None else f"{source}:"
    if not msg.startswith(where):
        out.append(f"does not start with {where!r}")
    if case.statement is not None and not re.search(rf"\bstatement {case.statement}\b", msg):
        out.append(f"does not name statement {case.statement}")
    if case.element is not None and not _word(case.element).search(msg):
        out.append(f"does not name element {case.element!r}")
    if case.param is not None and f"'{case.param}'" not in msg:
        out.append(f"does not name parameter '{case.param}'")
    if "\n" in msg:
        out.append("is not one line")
    return out


def build_error(text: str) -> str:
    """The NetlistError message for `text` built with Circuit (fails if it builds)."""
    with pytest.raises(NetlistError) as ei:
        Circuit(text)
    return str(ei.value)


def test_case_file_is_well_formed() -> None:
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids)), "duplicate @id in bad_netlists.txt"
    assert len(CASES) >= 60
    for c in CASES:
        assert c.expect.strip(), c.id


@pytest.mark.parametrize("case", _params())
def test_bad_netlist_text(case: BadCase) -> None:
    msg = build_error(case.text)
    missing = problems(msg, case, TEXT_SOURCE)
    assert not missing, f"{case.id}: {msg!r}: {missing}"
    # line endings must not matter: no final newline, or CRLF, give the same message
    assert build_error(case.text.rstrip("\n")) == msg
    assert build_error(case.text.replace("\n", "\r\n")) == msg


@pytest.mark.parametrize("case", _params())
def test_bad_netlist_file(case: BadCase, tmp_path: Path) -> None:
    path = tmp_path / f"{case.id}.exh"
    path.write_text(case.text)
    with pytest.raises(NetlistError) as ei:
        Circuit.from_file(path)
    msg = str(ei.value)
    missing = problems(msg, case, str(path))
    assert not missing, f"{case.id}: {msg!r}: {missing}"


def test_netlist_error_is_value_error() -> None:
    assert issubclass(excahyd.NetlistError, ValueError)


# ---- files --------------------------------------------------------------------------------
def test_from_file_missing_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "no_such_circuit.exh"
    with pytest.raises(NetlistError) as ei:
        Circuit.from_file(path)
    assert str(path) in str(ei.value)


def test_from_file_directory_names_it(tmp_path: Path) -> None:
    with pytest.raises(NetlistError) as ei:
        Circuit.from_file(tmp_path)
    assert str(tmp_path) in str(ei.value)


# ---- overrides ----------------------------------------------------------------------------
@pytest.fixture(scope="module")
def good() -> Circuit:
    return Circuit(GOOD)


def test_good_netlist_builds(good: Circuit) -> None:
    assert good.param("O1", "area") == 1e-6


def test_override_unknown_element(good: Circuit) -> None:
    with pytest.raises(NetlistError) as ei:
        good.override("ZZ9.area", 1e-6)
    msg = str(ei.value)
    assert "no element named 'ZZ9'" in msg
    assert "ZZ9.area" in msg


@pytest.mark.parametrize("key", ["area", "O1.", ".area", "O1.area.x"])
def test_override_malformed_key(good: Circuit, key: str) -> None:
    with pytest.raises(NetlistError) as ei:
        good.override(key, 1e-6)
    assert f"'{key}'" in str(ei.value)
    assert "element.parameter" in str(ei.value)


@pytest.mark.parametrize(
    ("key", "value", "expect"),
    [
        ("O1.aera", 1e-6, "unknown parameter 'aera' (did you mean 'area'?)"),
        ("O1.area", 5.0, "is outside the valid range [0, 1]"),
        ("O1.area", float("nan"), "is not a finite number"),
        ("O1.area", "1e", "'1e' is not a finite number"),
        ("O1.area", [(0.0, 1.0), (1.0, 2.0)], "is not a finite number"),
    ],
)
def test_override_bad_value_names_statement(good: Circuit, key: str, value: object,
                                            expect: str) -> None:
    with pytest.raises(NetlistError) as ei:
        good.override(key, value)  # type: ignore[arg-type]
    msg = str(ei.value)
    assert expect in msg
    assert msg.startswith(f"{TEXT_SOURCE}:4: statement 4 (orifice O1)"), msg


def test_override_from_file_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "c.exh"
    path.write_text(GOOD)
    c = Circuit.from_file(path)
    with pytest.raises(NetlistError) as ei:
        c.override("O1.area", 3.0)
    assert str(ei.value).startswith(f"{path}:4: statement 4 (orifice O1)")


def test_override_bad_table() -> None:
    c = Circuit(GOOD + "varorifice V1 in=P out=T stroke=0.01 table=[0:0, 0.01:1e-6]\n")
    with pytest.raises(NetlistError) as ei:
        c.override("V1.table", [(0.0, 0.0), (0.0, 1e-6)])
    assert "table x values must increase strictly" in str(ei.value)
    assert "parameter 'table'" in str(ei.value)
    with pytest.raises(NetlistError, match="needs at least 2 points"):
        c.override("V1.table", "[0:0]")


def test_override_leaves_original_usable(good: Circuit) -> None:
    with pytest.raises(NetlistError):
        good.override("O1.area", -1.0)
    good.step(1e-3)
    assert good.param("O1", "area") == 1e-6


# ---- long names and values ----------------------------------------------------------------
def test_longest_names_build() -> None:
    """63 characters is the longest element and node name (EXH_NAMELEN - 1)."""
    el, nd = "E" * 63, "N" * 63
    c = Circuit(f"excahyd 1\ntank T\nnode {nd} V=1e-3\norifice {el} in={nd} out=T area=1e-6\n")
    assert el in c.element_names and nd in c.node_names
    assert f"{el}.Q" in c.signal_names and f"{nd}.p" in c.signal_names


def test_node_name_too_long() -> None:
    nd = "N" * 64
    msg = build_error(f"excahyd 1\ntank T\nnode P V=1e-3\norifice O1 in=P out={nd} area=1e-6\n")
    assert msg.startswith("<netlist>:4: statement 4 (orifice O1): parameter 'out'"), msg
    assert "is not a node name" in msg


@pytest.mark.parametrize(
    ("line", "expect"),
    [
        ("x" * 100_000 + " O1 in=P out=T area=1e-6", "unknown element type"),
        ("orifice O1 in=P out=T area=1e-6 " + "k" * 100_000 + "=1", "unknown parameter"),
        ("orifice O1 in=P out=T area=" + "1" * 100_000, "is not a finite number"),
        ("orifice O1 in=P out=T area=" + "1" + "0" * 400 + ".5", "is not a finite number"),
        ("orifice " + "E" * 100_000 + " in=P out=T area=1e-6", "name longer than 63"),
        ("orifice O1 in=P out=" + "N" * 100_000 + " area=1e-6", "is not a node name"),
        ("varorifice V1 in=P out=T stroke=0.01 table=["
         + ",".join(f"{i}e-6:{i}e-9" for i in range(20_000)) + ",0:0]",
         "table x values must increase strictly"),
    ],
    ids=["type", "key", "value", "long-decimal", "name", "node", "table"],
)
def test_huge_tokens_fail_cleanly(line: str, expect: str) -> None:
    msg = build_error("excahyd 1\ntank T\nnode P V=1e-3\n" + line + "\n")
    assert msg.startswith("<netlist>:4: statement 4"), msg[:200]
    assert expect in msg or len(msg) >= 1000, msg[:200]  # the 1 kB message may cut the tail


def test_long_table_builds() -> None:
    """A 20000-point table is accepted and evaluated (x strictly increasing)."""
    pts = ",".join(f"{i * 5e-7:.7e}:{i * 1e-10:.7e}" for i in range(20_000))
    c = Circuit(GOOD + f"varorifice V1 in=P out=T stroke=0.01 table=[{pts}]\n")
    c.set("V1.cmd", 0.5)
    c.step(1e-3)
    assert c["V1.A"] > 0


# ---- many statements ----------------------------------------------------------------------
N_MANY = 5000


def test_many_orifices_build_and_step() -> None:
    text = "excahyd 1\ntank T\nnode P V=1e-3 p0=1e6\n" + "".join(
        f"orifice O{i} in=P out=T area=1e-9\n" for i in range(N_MANY))
    t0 = time.perf_counter()
    c = Circuit(text)
    build = time.perf_counter() - t0
    assert len(c.element_names) == N_MANY + 2
    n_solver = sum(s.startswith("solver.") for s in c.signal_names)
    assert len(c.signal_names) == 4 * 2 + 3 * N_MANY + n_solver  # 4 per node, 3 per orifice
    c.step(1e-4)
    # By hand: each 1e-9 m^2 orifice is laminar at 1 MPa (Dh = 3.6e-5 m, transition
    # pt = rho/2 (Recrit nu/(Cd Dh))^2 = 42 MPa), conductance 5/4 Qt/pt = 5.7e-15 m^3/(s Pa);
    # 5000 of them: G = 2.9e-11. E(1 MPa, alpha = 0.005) = 7.9e8 Pa, so the time constant is
    # V/(E G) = 44 ms and 0.1 ms drops p by ~0.23 %: between 0 and 1 % with wide margin.
    assert 0.99e6 < c["P.p"] < 1e6
    assert build < 10.0  # measured ~0.1 s; a quadratic blow-up would show here


def test_many_statements_on_one_line() -> None:
    text = "excahyd 1; tank T; node P V=1e-3; " + "; ".join(
        f"orifice O{i} in=P out=T area=1e-9" for i in range(N_MANY))
    c = Circuit(text)
    assert len(c.element_names) == N_MANY + 2


def test_error_after_many_statements_names_its_line() -> None:
    """Statement and line numbers stay right deep into a long netlist with comments."""
    lines = ["excahyd 1", "tank T", "node P V=1e-3"]
    for i in range(N_MANY):
        lines.append(f"orifice O{i} in=P out=T area=1e-9  # element {i}")
        if i % 100 == 0:
            lines.append("")  # blank lines count for lines, not for statements
    bad_line = len(lines) + 1
    lines.append("orifice BAD in=P out=T area=2")
    msg = build_error("\n".join(lines) + "\n")
    assert msg.startswith(f"<netlist>:{bad_line}: statement {N_MANY + 4} (orifice BAD): "
                          "parameter 'area'"), msg


def test_duplicate_far_apart_names_first_use() -> None:
    text = "excahyd 1\ntank T\nnode P V=1e-3\n" + "".join(
        f"orifice O{i} in=P out=T area=1e-9\n" for i in range(N_MANY)) + \
        "orifice O7 in=P out=T area=1e-9\n"
    msg = build_error(text)
    assert msg.startswith(f"<netlist>:{N_MANY + 4}: statement {N_MANY + 4} (orifice O7): ")
    assert "duplicate name 'O7' (statement 11 uses it)" in msg


def test_overrides_apply_together_and_add_fluid_and_solver() -> None:
    """Several overrides are applied together and checked once: a relief's pcrack can be
    raised above its old pfull in either order; a fluid or solver key adds the statement a
    netlist lacks; the last value given for a parameter wins."""
    c = Circuit("excahyd 1\ntank T\nnode P V=1e-3\n"
                "relief K in=P out=T pcrack=10e6 pfull=11e6 amax=1e-5\n")
    for items in ([("K.pcrack", 12e6), ("K.pfull", 13e6)],
                  [("K.pfull", 13e6), ("K.pcrack", 12e6)]):
        d = c.overrides(items)
        assert (d.param("K", "pcrack"), d.param("K", "pfull")) == (12e6, 13e6)
    with pytest.raises(NetlistError, match="must exceed the cracking pressure"):
        c.override("K.pcrack", 12e6)  # alone it contradicts pfull = 11e6
    d = c.overrides([("fluid.rho", 900.0), ("solver.rtol", 1e-8), ("fluid.rho", 880.0)])
    lines = d.netlist.splitlines()
    assert "fluid rho=880.0" in lines and "solver rtol=1e-08" in lines
    assert c.netlist.count("fluid") == 0  # the original is untouched
