"""Numbers the docs quote from committed results must match those results.

A number in docs/*.md or README.md quoted from a file under results/ or bench/ is a Markdown link to
that file (relative to the doc) whose title says which value:

    [0.167](../results/seeds100/magma_chamber/study/timing_offset.csv "planner=optimal value=0.025 : excess_mgal")
    [1.96](../bench/report.json "/optimal_qp_solve_s/median*1000") ms

* CSV: `selector : column`. The selector is space-separated `column=value` pairs, all of which must
  match (numerically when both sides are numbers, else as strings; quote a value holding spaces with
  single quotes, `parameter='a b, c'`, and an empty one as `stencil=''`); exactly one row must match.
  The column may be scaled, `value*1000` or `value/1e-3`, or aggregated over the matching rows,
  `min(value)`, `max(value)`, `mean(value)` (then one or more rows may match).
* JSON: a JSON pointer, optionally scaled with `*k` (no `/k`: a pointer's segments use `/`).
* Markdown (only for what no CSV or JSON holds, e.g. a run time in a summary.md's header):
  `re:` and a regular expression with one group, which must match exactly once in the file:
  `"re:Pareto sweep .* in ([0-9.]+) s on 2 threads"`.
* The link text (a number: sign, `−` or `-`, decimals, optional exponent: `-1.985`, `1.11e-4`) must be
  the source value rounded to the digits the text gives (at an exact tie either way). Units stay
  outside the link; an interval is `[19.0](…) [[18.6](…), [19.3](…)]`.

Every link into results/ or bench/ that has a title, or whose text is a number, is checked: a missing
file or column, a selector matching no row or several, a title that does not parse, a text that is not
a number, or a value that does not round to the text fails, naming doc:line, the link and the value.
Links in code spans and fenced blocks are examples and are not checked. Run it alone with
`.venv/bin/python -m pytest -q tests/test_doc_numbers.py`.

After regenerating results, `.venv/bin/python tests/test_doc_numbers.py --update` rewrites every linked number
to its source's value at the digits it quoted and lists each change; the prose around a number that
moved (a claim, a ratio worked out from it) is then yours to reread.
"""
import csv
import json
import math
import pathlib
import re
import shlex
from decimal import Decimal, InvalidOperation

import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent
SOURCE_DIRS = ("results", "bench")

# [text](target "title"): text without brackets (so "[[18.6](...), ...]" finds the inner link),
# target without spaces or parentheses, title in double quotes (may hold parentheses).
LINK = re.compile(r'\[([^\[\]]*)\]\(([^()\s]+)(?:\s+"([^"]*)")?\)')
NUMBER = re.compile(r"^[+\-\u2212]?(\d+(\.\d*)?|\.\d+)([eE][+\-\u2212]?\d+)?$")
COLUMN = re.compile(
    r"^(?:(?P<agg>min|max|mean)\((?P<acol>[^()]+)\)|(?P<col>[^*/()]+?))"
    r"(?:\s*(?P<op>[*/])\s*(?P<k>[0-9.eE+\-]+))?$"
)
JSON_SCALE = re.compile(r"^(?P<ptr>/\S*?)(?:\s*\*\s*(?P<k>[0-9.eE+\-]+))?$")


class DocNumberError(Exception):
    """A quoted number that does not match its source (or cannot be checked)."""


def parse_number(text):
    """The Decimal a link text quotes, or None if it is not a number."""
    t = text.strip().replace("\u2212", "-")
    if not NUMBER.match(text.strip()):
        return None
    try:
        return Decimal(t)
    except InvalidOperation:
        return None


def matches_rounded(text_value, value):
    """True if `value` rounded to the digits of `text_value` is `text_value` (either way at a tie)."""
    if value is None or math.isnan(value) or math.isinf(value):
        return False
    quantum = Decimal(1).scaleb(text_value.as_tuple().exponent)
    # repr gives the shortest decimal that round-trips, i.e. the number the CSV holds.
    return abs(Decimal(repr(float(value))) - text_value) <= quantum / 2


def as_float(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return None


def cell_matches(cell, want):
    a, b = as_float(cell), as_float(want)
    if a is not None and b is not None:
        return a == b
    return cell == want


def parse_selector(selector):
    """'a=1 b='x y'' -> [('a', '1'), ('b', 'x y')]."""
    try:
        tokens = shlex.split(selector)
    except ValueError as e:
        raise DocNumberError(f"selector {selector!r} does not parse: {e}")
    pairs = []
    for tok in tokens:
        if "=" not in tok:
            raise DocNumberError(f"selector term {tok!r} is not column=value")
        k, v = tok.split("=", 1)
        pairs.append((k, v))
    return pairs


def scale(value, op, k):
    if op is None:
        return value
    factor = float(k)
    return value * factor if op == "*" else value / factor


_csv_cache = {}


def read_csv(path):
    if path not in _csv_cache:
        with open(path, newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
        if not rows:
            raise DocNumberError(f"{path} is empty")
        header = rows[0]
        # summary.csv repeats its header inside the file; such a row is not data.
        _csv_cache[path] = (header, [dict(zip(header, r)) for r in rows[1:] if r != header])
    return _csv_cache[path]


_select_cache = {}


def select(path, rows, pairs):
    """The rows matching every pair; string pairs first (cheap), then the numeric ones."""
    key = (path, pairs)
    if key not in _select_cache:
        strings = [(k, v) for k, v in pairs if as_float(v) is None]
        numbers = [(k, v) for k, v in pairs if as_float(v) is not None]
        picked = [r for r in rows if all(r[k] == v for k, v in strings)]
        _select_cache[key] = [r for r in picked if all(cell_matches(r[k], v) for k, v in numbers)]
    return _select_cache[key]


def csv_value(path, title):
    """The value `title` ('selector : column') selects in the CSV at `path`."""
    if " : " not in f" {title} ":
        raise DocNumberError(f"title {title!r} has no ' : column'")
    selector, column = (s.strip() for s in f" {title} ".rsplit(" : ", 1))
    m = COLUMN.match(column)
    if not m:
        raise DocNumberError(f"column expression {column!r} does not parse")
    col = (m.group("acol") or m.group("col")).strip()
    header, rows = read_csv(path)
    pairs = parse_selector(selector)
    for k, _ in pairs + [(col, None)]:
        if k not in header:
            raise DocNumberError(f"no column {k!r} in {path.name} (columns: {', '.join(header)})")
    picked = select(path, rows, tuple(pairs))
    agg = m.group("agg")
    if not picked or (agg is None and len(picked) != 1):
        raise DocNumberError(f"selector {selector!r} matches {len(picked)} rows, not exactly one")
    values = [as_float(r[col]) for r in picked]
    if any(v is None for v in values):
        raise DocNumberError(f"column {col!r} is not numeric in the selected rows: {[r[col] for r in picked]}")
    if agg == "min":
        v = min(values)
    elif agg == "max":
        v = max(values)
    elif agg == "mean":
        v = sum(values) / len(values)
    else:
        v = values[0]
    return scale(v, m.group("op"), m.group("k"))


def json_value(path, title):
    m = JSON_SCALE.match(title.strip())
    if not m:
        raise DocNumberError(f"title {title!r} is not a JSON pointer ('/a/b', optionally '*k')")
    with open(path, encoding="utf-8") as f:
        node = json.load(f)
    for part in m.group("ptr").split("/")[1:]:
        part = part.replace("~1", "/").replace("~0", "~")
        if isinstance(node, list) and part.isdigit() and int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        else:
            raise DocNumberError(f"JSON pointer {m.group('ptr')!r}: no {part!r} in {path.name}")
    if isinstance(node, bool) or not isinstance(node, (int, float)):
        raise DocNumberError(f"JSON pointer {m.group('ptr')!r} is not a number: {node!r}")
    return scale(float(node), "*" if m.group("k") else None, m.group("k"))


def markdown_value(path, title):
    if not title.startswith("re:"):
        raise DocNumberError(f"title {title!r}: a Markdown source needs 're:' and a regular expression")
    try:
        pattern = re.compile(title[3:])
    except re.error as e:
        raise DocNumberError(f"regular expression {title[3:]!r} does not compile: {e}")
    if pattern.groups != 1:
        raise DocNumberError(f"regular expression {title[3:]!r} needs exactly one group")
    found = pattern.findall(path.read_text(encoding="utf-8"))
    if len(found) != 1:
        raise DocNumberError(f"regular expression {title[3:]!r} matches {len(found)} times in {path.name}, not once")
    value = as_float(found[0].replace("\u2212", "-"))
    if value is None:
        raise DocNumberError(f"regular expression {title[3:]!r} captured {found[0]!r}, not a number")
    return value


def source_value(path, title):
    if not path.is_file():
        raise DocNumberError(f"no file {path}")
    if path.suffix == ".md":
        return markdown_value(path, title)
    if path.suffix == ".csv":
        return csv_value(path, title)
    if path.suffix == ".json":
        return json_value(path, title)
    raise DocNumberError(f"{path.name}: only .csv, .json and .md sources can be checked")


def check_link(doc, text, target, title):
    """Raise DocNumberError unless the link's text is the value its title selects."""
    quoted = parse_number(text)
    if quoted is None:
        raise DocNumberError(f"link text {text!r} is not a number")
    if title is None:
        raise DocNumberError("a number linked to a result needs a title saying which value")
    path = (doc.parent / target.split("#")[0]).resolve()
    value = source_value(path, title)
    if not matches_rounded(quoted, value):
        raise DocNumberError(f"quotes {text}, the source holds {value!r}")
    return value


def strip_code(line):
    return re.sub(r"`[^`]*`", lambda m: " " * len(m.group(0)), line)


def result_links(lines, doc, root=ROOT):
    """(line index, match) of every result link among a doc's `lines` (outside code)."""
    fenced = False
    for i, line in enumerate(lines):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if fenced:
            continue
        for m in LINK.finditer(strip_code(line)):
            text, target, title = m.group(1), m.group(2), m.group(3)
            if re.match(r"^[a-z]+:", target):
                continue
            resolved = (doc.parent / target.split("#")[0]).resolve()
            try:
                top = resolved.relative_to(root).parts[0]
            except (ValueError, IndexError):
                continue
            if top not in SOURCE_DIRS:
                continue
            if title is None and parse_number(text) is None:
                continue  # a plain link to a file (a figure, a summary), not a quoted number
            yield i, m


def links_of(doc, root=ROOT):
    """(line number, text, target, title) of every result link in `doc` (outside code)."""
    for i, m in result_links(doc.read_text(encoding="utf-8").splitlines(), doc, root):
        yield i + 1, m.group(1), m.group(2), m.group(3)


def format_like(text, value):
    """`value` written with the digits, notation and sign style of `text`."""
    t = text.strip()
    mantissa, _, exponent = t.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    if exponent:
        m, _, e = f"{value:.{decimals}e}".partition("e")
        out = f"{m}e{int(e)}"
    else:
        out = f"{value:.{decimals}f}"
        if "." in mantissa and decimals == 0:
            out += "."
    if out.startswith("-") and "\u2212" in t:
        out = "\u2212" + out[1:]
    elif t.startswith("+") and not out.startswith("-"):
        out = "+" + out
    return out


def update(doc, root=ROOT):
    """Rewrite the stale linked numbers of `doc` in place; returns (line, old, new) per change."""
    lines = doc.read_text(encoding="utf-8").split("\n")
    changes, edits = [], []
    for i, m in result_links(lines, doc, root):
        text, target, title = m.group(1), m.group(2), m.group(3)
        if title is None or parse_number(text) is None:
            continue  # the test names what cannot be checked
        try:
            value = source_value((doc.parent / target.split("#")[0]).resolve(), title)
        except (DocNumberError, OSError):
            continue
        if not matches_rounded(parse_number(text), value):
            new = format_like(text, value)
            changes.append((i + 1, text, new))
            edits.append((i, m.start(1), m.end(1), new))
    for i, start, end, new in reversed(edits):  # right to left keeps earlier offsets valid
        lines[i] = lines[i][:start] + new + lines[i][end:]
    if changes:
        doc.write_text("\n".join(lines), encoding="utf-8")
    return changes


def docs():
    return sorted((ROOT / "docs").glob("*.md")) + [ROOT / "README.md"]


def test_every_quoted_result_matches_its_source():
    failures, checked = [], 0
    for doc in docs():
        for n, text, target, title in links_of(doc):
            try:
                check_link(doc, text, target, title)
                checked += 1
            except (DocNumberError, OSError) as e:
                failures.append(f"{doc.relative_to(ROOT)}:{n}: [{text}]({target} \"{title}\"): {e}")
    assert not failures, f"{len(failures)} of {len(failures) + checked} quoted numbers fail:\n" + "\n".join(failures)


# The checker itself: quotes the docs once carried, checked against the committed results, must fail.

CASE_STUDY = ROOT / "docs" / "case-study.md"
MC = "../results/seeds100/magma_chamber/summary.csv"
TIMING = "../results/seeds100/magma_chamber/study/timing_offset.csv"
ON = "table={t} sampling=interval_mean planner=optimal estimator=on"

STALE = [
    # eq 8 for the optimal planner: excess and prediction at d = 25, 50, 100, 200 ms
    *[(t, TIMING, f"planner=optimal value={d} : excess_mgal")
      for t, d in [("0.198", 0.025), ("0.386", 0.05), ("0.756", 0.1), ("1.499", 0.2)]],
    *[(t, TIMING, f"planner=optimal value={d} : predicted_mgal")
      for t, d in [("0.190", 0.025), ("0.381", 0.05), ("0.761", 0.1), ("1.522", 0.2)]],
    # "Altitudes": the optimal planner's minimum and mean altitude with its interval
    ("9.07", MC, ON.format(t="altitude") + " metric=min_altitude_over_seeds_m : value"),
    ("19.0", MC, ON.format(t="altitude") + " metric=mean_altitude_m : value"),
    ("18.6", MC, ON.format(t="altitude") + " metric=mean_altitude_m : ci_low"),
    ("19.3", MC, ON.format(t="altitude") + " metric=mean_altitude_m : ci_high"),
    # the optimal planner's in-band jerk
    ("1.04e-4", MC, ON.format(t="mechanism") + " metric=inband_jerk_rms_m_per_s3 : value"),
    # post-processing: the optimal planner's delta-hat scatter (delay) over the 100 seeds
    ("31", MC, ON.format(t="response:delay") + " stencil=3-point metric=delay_ms_min : value"),
    ("66", MC, ON.format(t="response:delay") + " stencil=3-point metric=delay_ms_max : value"),
]

CURRENT = [
    ("0.167", TIMING, "planner=optimal value=0.025 : excess_mgal"),
    ("1.278", TIMING, "planner=optimal value=0.2 : predicted_mgal"),
    ("8.90", MC, ON.format(t="altitude") + " metric=min_altitude_over_seeds_m : value"),
    ("18.57", MC, ON.format(t="altitude") + " metric=mean_altitude_m : value"),
    ("1.11e-4", MC, ON.format(t="mechanism") + " metric=inband_jerk_rms_m_per_s3 : value"),
    ("111.4e-6", MC, ON.format(t="mechanism") + " metric=inband_jerk_rms_m_per_s3 : value"),
    ("29.0", MC, ON.format(t="response:delay") + " stencil=3-point metric=delay_ms_min : value"),
    ("64.2", MC, ON.format(t="response:delay") + " stencil=3-point metric=delay_ms_max : value"),
]


@pytest.mark.parametrize("text,target,title", STALE)
def test_a_stale_quote_is_rejected(text, target, title):
    with pytest.raises(DocNumberError, match="quotes"):
        check_link(CASE_STUDY, text, target, title)


@pytest.mark.parametrize("text,target,title", CURRENT)
def test_the_current_value_is_accepted(text, target, title):
    check_link(CASE_STUDY, text, target, title)


def test_the_stale_quotes_are_gone_from_the_docs():
    text = CASE_STUDY.read_text(encoding="utf-8")
    for stale in ["0.198, 0.386, 0.756, 1.499", "0.190, 0.381, 0.761, 1.522", "**9.07 m**",
                  "19.0 [18.6, 19.3]", "1.04e-4"]:
        assert stale not in text, stale


@pytest.mark.parametrize("text,target,title,why", [
    ("0.214", MC, "table=table2 sampling=stencil_matched planner=constant_depth : value", "matches 6 rows"),
    ("0.214", MC, "table=table2 sampling=stencil_matched planner=constant_depth metric=std_mgal : value",
     "matches 2 rows"),
    ("0.214", MC, "table=nosuch : value", "matches 0 rows"),
    ("0.214", MC, ON.format(t="table2") + " stencil=3-point metric=std_mgal : nosuch", "no column 'nosuch'"),
    ("0.214", MC, "nosuch=1 : value", "no column 'nosuch'"),
    ("0.214", "../results/nosuch.csv", "a=1 : value", "no file"),
    ("0.214", "../results/seeds100/magma_chamber/fig5.png", "a=1 : value", "only .csv, .json and .md"),
    ("0.214", "../results/seeds100/magma_chamber/summary.md", "a=1 : value", "needs 're:'"),
    ("150.2", "../results/seeds100/magma_chamber/summary.md", r"re:nothing like ([0-9.]+) this", "matches 0 times"),
    ("150.2", "../results/seeds100/magma_chamber/summary.md", r"re:([0-9.]+)", "not once"),
    ("150.2", "../results/seeds100/magma_chamber/summary.md", r"re:sweep .* in [0-9.]+ s", "exactly one group"),
    ("about 0.2", MC, ON.format(t="table2") + " stencil=3-point metric=std_mgal : value", "not a number"),
    ("0.214", MC, None, "needs a title"),
    ("0.214", MC, "table=table2 sampling=interval_mean", "no ' : column'"),
    ("0.214", MC, "table2 : value", "not column=value"),
    ("1.49", "../bench/report.json", "/nosuch/median", "no 'nosuch'"),
    ("1.49", "../bench/report.json", "/peak_rss_mb", "not a number"),
])
def test_a_bad_reference_is_rejected(text, target, title, why):
    with pytest.raises(DocNumberError, match=re.escape(why)):
        check_link(CASE_STUDY, text, target, title)


def test_rounding_and_scales():
    assert matches_rounded(Decimal("0.167"), 0.1675) and matches_rounded(Decimal("0.168"), 0.1675)
    assert not matches_rounded(Decimal("0.166"), 0.1675)
    assert matches_rounded(Decimal("-55.58"), -55.5811) and not matches_rounded(Decimal("55.58"), -55.5811)
    assert matches_rounded(Decimal("1.11e-4"), 1.1139e-4) and not matches_rounded(Decimal("1.1e-4"), 1.16e-4)
    assert parse_number("\u22121.985") == Decimal("-1.985") and parse_number("1.0 m") is None
    v = check_link(CASE_STUDY, "2.97e-2", MC, ON.format(t="mechanism").replace("optimal", "constant_depth")
                   + " metric=inband_jerk_rms_m_per_s3 : value*1000")
    assert abs(v - 2.9688e-2) < 1e-5
    check_link(CASE_STUDY, "29.69", MC, ON.format(t="mechanism").replace("optimal", "constant_depth")
               + " metric=inband_jerk_rms_m_per_s3 : value/1e-6")
    check_link(CASE_STUDY, "0.00", TIMING, "planner=optimal : min(excess_mgal)")
    check_link(CASE_STUDY, "1.26", TIMING, "planner=optimal : max(excess_mgal)")
    check_link(CASE_STUDY, "138.4", "../results/seeds100/magma_chamber/summary.md",
               r"re:Pareto sweep .* in ([0-9.]+) s on 2 threads")
    with pytest.raises(DocNumberError, match="quotes"):
        check_link(CASE_STUDY, "232.5", "../results/seeds100/magma_chamber/summary.md",
                   r"re:Pareto sweep .* in ([0-9.]+) s on 2 threads")


def test_links_are_found_in_a_doc(tmp_path):
    (tmp_path / "docs").mkdir()
    doc = tmp_path / "docs" / "probe.md"
    doc.write_text(
        '`[1](../results/x.csv "a=1 : b")` is code.\n'
        '[Fig](../results/seeds100/magma_chamber/fig5.png) and [summary](../results/a.md) are files.\n'
        '[19.0](../results/a.csv "a=1 : b") [[18.6](../results/a.csv "a=1 : c"), [19.3](../bench/r.json "/x")] m\n'
        '[2.0](../results/a.csv) has no title; [x](other.md "t") is not a result.\n',
        encoding="utf-8")
    found = [(n, t) for n, t, _, _ in links_of(doc, root=tmp_path.resolve())]
    assert found == [(3, "19.0"), (3, "18.6"), (3, "19.3"), (4, "2.0")]


def test_update_rewrites_a_stale_number_at_its_digits(tmp_path):
    src = tmp_path / "results" / "r.csv"
    src.parent.mkdir()
    src.write_text("k,v\na,-0.16749\nb,0.000111\n")
    doc = tmp_path / "docs" / "d.md"
    doc.parent.mkdir()
    doc.write_text('x [\u22120.198](../results/r.csv "k=a : v") y [1.04e-4](../results/r.csv "k=b : v") `[9](../results/r.csv "k=a : v")`\n')
    assert update(doc, tmp_path) == [(1, "\u22120.198", "\u22120.167"), (1, "1.04e-4", "1.11e-4")]
    assert doc.read_text() == 'x [\u22120.167](../results/r.csv "k=a : v") y [1.11e-4](../results/r.csv "k=b : v") `[9](../results/r.csv "k=a : v")`\n'
    assert update(doc, tmp_path) == []



def test_a_json_pointer_with_a_scale(tmp_path):
    # A synthetic report: the committed bench/report.json moves with every bench run.
    (tmp_path / "bench").mkdir()
    (tmp_path / "bench" / "report.json").write_text('{"qp": {"median": 0.001033941}, "runs": [3, 4]}')
    doc = tmp_path / "docs" / "d.md"
    check_link(doc, "1.03", "../bench/report.json", "/qp/median*1000")
    check_link(doc, "4", "../bench/report.json", "/runs/1")
    with pytest.raises(DocNumberError, match="quotes"):
        check_link(doc, "1.96", "../bench/report.json", "/qp/median*1000")


if __name__ == "__main__":
    import sys

    if sys.argv[1:] != ["--update"]:
        sys.exit("usage: .venv/bin/python tests/test_doc_numbers.py --update")
    for d in docs():
        for n, old, new in update(d):
            print(f"{d.relative_to(ROOT)}:{n}: {old} -> {new}")
