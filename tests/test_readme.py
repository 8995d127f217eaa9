"""The README is a front page that cannot lie: short, its commands first, every target, file and link it names
exists, and each measured time it quotes is the one ``book/variants.yaml`` records (and the book prints).

Links into the built book (``book/_build/html/…``) are checked here against the book's sources (its table of
contents and templates) and, after a real build, in ``tests/test_pipeline_e2e.py``."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text()
LINES = README.splitlines()
BOOK_HTML = "book/_build/html/"


def _links() -> list[str]:
    return re.findall(r"\]\(([^)\s]+)\)", README)


def book_page_source(link: str) -> Path | None:
    """The source of a built book page the README links to: ``generated/x.html`` ← ``book/templates/x.md``,
    ``x.html`` ← ``book/x.md``; None when the link is not into the built book."""
    if not link.startswith(BOOK_HTML):
        return None
    page = link[len(BOOK_HTML):].split("#")[0]
    if page == "generated/provenance.html":  # the one page written by code, not from a template
        return REPO / "src" / "forceest" / "book" / "provenance.py"
    if page.startswith("generated/"):
        return REPO / "book" / "templates" / (Path(page).stem + ".md")
    return REPO / "book" / (Path(page).stem + ".md")


def test_the_readme_is_a_front_page():
    assert len(LINES) <= 120, f"README.md has {len(LINES)} lines (at most 120)"
    first = "\n".join(LINES[:30])
    assert "make repro" in first and "make test" in first, "the two commands belong in the first 30 lines"
    for n, line in enumerate(LINES, 1):
        if line.startswith("|"):
            for cell in line.strip("|").split("|"):
                assert len(cell.strip()) <= 200, f"README.md:{n}: a table cell of {len(cell.strip())} characters"
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b", README), "a date in the README (history goes to CHANGELOG.md)"
    for word in re.findall(r"\b[0-9a-f]{7,40}\b", README):
        assert not re.search(r"[a-f]", word) or not re.search(r"\d", word), f"a commit hash in the README: {word}"


def test_every_make_target_it_names_exists():
    makefile = (REPO / "Makefile").read_text()
    targets = set(re.findall(r"^([a-z][\w-]*):", makefile, re.M))
    named = set(re.findall(r"\bmake ([a-z][\w-]*)", README))
    assert named and named <= targets, f"make targets the README names but the Makefile lacks: {named - targets}"


def _outputs() -> set[str]:
    stages = yaml.safe_load((REPO / "dvc.yaml").read_text())["stages"]
    outs = set()
    for st in stages.values():
        st = st.get("do", st)
        for o in st.get("outs", []) + st.get("metrics", []) + st.get("plots", []):
            outs.add(next(iter(o)) if isinstance(o, dict) else o)
    return outs


def test_every_file_it_names_exists_or_is_an_output_of_the_pipeline():
    outs = _outputs()
    named = {p.rstrip("/") for p in re.findall(r"`((?:params|results|data|models|book|environment|src|tests|"
                                                   r"benchmarks|\.ci)/[^`\s]*|[\w.-]+\.(?:yaml|md|cff|lock))`",
                                                   README)}
    assert len(named) >= 8
    for path in sorted(named):
        if (REPO / path).exists():
            continue
        produced = any(o == path or o.startswith(path + "/") or path.startswith(o.rstrip("/") + "/")
                       or re.sub(r"\$\{item\}", "x", o).startswith(path) for o in outs)
        built = path.startswith("book/_build")
        assert produced or built, f"README names {path}: neither in the repository nor an output of dvc.yaml"


def test_every_link_resolves():
    links = _links()
    toc = (REPO / "book" / "_toc.yml").read_text()
    assert len(links) >= 10
    for link in links:
        assert not re.match(r"^[a-z]+://", link), f"README links outside the repository: {link}"
        source = book_page_source(link)
        if source is None:
            assert (REPO / link.split("#")[0]).exists(), f"README links to a missing file: {link}"
            continue
        assert source.is_file(), f"README links to a book page with no source: {link} ({source})"
        entry = "generated/" + source.stem if source.suffix == ".py" else \
            source.relative_to(REPO / "book").with_suffix("").as_posix().replace("templates/", "generated/")
        assert f"file: {entry}\n" in toc, f"README links to a page the book's _toc.yml does not list: {link}"
        if "#" in link:
            anchor = link.split("#")[1]
            headings = {re.sub(r"[^\w]+", "-", h.strip().lower()).strip("-")
                        for h in re.findall(r"^#+ (.+)$", source.read_text(), re.M)}
            assert anchor in headings, f"README links to {link}: no heading gives #{anchor}"


def test_each_measured_time_is_the_recorded_one():
    record = yaml.safe_load((REPO / "book" / "variants.yaml").read_text())["variants"]
    rows = {}
    for line in LINES:
        m = re.match(r"\| `(params(?:/\w+)?\.yaml)` \| .* \| (.+) \|$", line)
        if m:
            rows[m.group(1)] = m.group(2)
    assert set(rows) == {v["file"] for v in record.values()}, "README's Variants table and book/variants.yaml"
    for v in record.values():
        cell = rows[v["file"]]
        if v["wall_s"] is None:
            assert "not run" in cell or "not timed" in cell, f"{v['file']}: the README gives a time that was not " \
                f"measured: {cell}"
        else:
            minutes = int(re.search(r"(\d+) min", cell).group(1))
            assert minutes == round(v["wall_s"] / 60), f"{v['file']}: README {cell}, recorded {v['wall_s']} s"


def test_the_sizes_it_quotes_are_the_params_files():
    from forceest.base.config import load_params

    rows = {m.group(1): m.group(2) for m in re.finditer(r"^\| `(params(?:/\w+)?\.yaml)` \| (.*) \|", README, re.M)}
    for file, row in rows.items():
        p = load_params(REPO / file)
        curve = "learning curve" in row  # its sizes are the curve's, not the main run's
        for n, unit in re.findall(r"(\d+) (min (?:of )?free space|epochs|seeds)", row):
            actual = {"min": max(p.curve.minutes) if curve else p.sim.freespace_s / 60,
                      "epochs": max(p.curve.epochs) if curve else p.lstm.epochs,
                      "seeds": 1 + p.replicates.count}[unit.split()[0]]
            assert float(n) == actual, f"README, {file}: {n} {unit}, but the file says {actual:g}"
