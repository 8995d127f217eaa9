"""Render the chapter templates into ``book/generated`` and build the HTML and the PDF."""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

from forceest import studies
from forceest.base import text
from forceest.base.config import load_params
from forceest.book import links, provenance, sphinx_ext  # noqa: F401 (sphinx_ext: loaded by _config.yml)
from forceest.book.context import Context
from forceest.report.registry import FIGURES

#: the studies' folders: each holds its book section's template (``factorial/chapter.md``)
STUDIES = Path(studies.__file__).parent
PROVENANCE = "provenance.md"  #: the one generated page that differs between two builds of the same results
PDF_NAME = "forceest-book.pdf"
#: the intro's PDF line (book/templates/intro.md): kept as a link where the PDF was printed, else replaced by why
PDF_SPAN = re.compile(r'<span id="forceest-pdf">.*?</span>', re.DOTALL)
INTRO_HTML = Path("generated") / "intro.html"


def _copy_results(root: Path, gen: Path) -> None:
    """Only what the pipeline declares: no leftover of a removed stage, no partial or temp file."""
    (gen / "figures").mkdir()
    for name in FIGURES:
        for ext in ("png", "svg", "csv"):
            shutil.copy(root / "results" / "figures" / f"{name}.{ext}", gen / "figures" / f"{name}.{ext}")
    for ext in ("png", "svg", "csv"):  # the calibration stage's trace
        shutil.copy(root / "results" / "calibration" / f"fig_calibration.{ext}", gen / "figures")
    shutil.copytree(root / "results" / "tables", gen / "tables", ignore=shutil.ignore_patterns(".*"))
    shutil.copy(root / "results" / "paper_comparison.csv", gen / "tables" / "paper_comparison.csv")
    shutil.copy(root / "results" / "claims.csv", gen / "tables" / "claims.csv")


#: template syntax that would come out of a template as text (``{{ … }}`` inside a string an expression prints)
UNRENDERED = re.compile(r"\{\{|\{%|%\}")


def unrendered(env, source: str) -> list[str]:
    """The string constants of a template that hold template syntax: Jinja prints them as they are. (Its sources are
    checked, not its pages: a file name or a params value may hold ``{{`` and is shown as text.)"""
    from jinja2 import nodes

    return [n.value[:160] for n in env.parse(source).find_all(nodes.Const)
            if isinstance(n.value, str) and UNRENDERED.search(n.value)]


def environment(book: Path):
    """The chapters' Jinja environment: the pages' templates (``book/templates``), and each study's section in its
    folder (``factorial/chapter.md``), included by the page that shows it; an undefined name is an error."""
    from jinja2 import Environment, FileSystemLoader, StrictUndefined

    env = Environment(loader=FileSystemLoader([book / "templates", STUDIES]), undefined=StrictUndefined,
                      keep_trailing_newline=True)
    env.filters.update(md_text=text.md_text, md_code=text.md_code)  # a value from params or data: inert text
    return env


def render(root: Path, params_file: Path) -> Path:
    """Copy results into book/generated and render the chapter templates and the provenance page."""
    root = Path(root)
    book = root / "book"
    gen = book / "generated"
    if gen.exists():
        shutil.rmtree(gen)
    (gen / "notebooks").mkdir(parents=True)
    _copy_results(root, gen)
    ctx = Context(root, load_params(params_file), Path(params_file))
    for nb in ctx.results.graph.notebooks():
        shutil.copy(root / nb, gen / "notebooks" / Path(nb).name)
    env = environment(book)
    for tpl in [*(ch.template for ch in ctx.studies), *sorted((book / "templates").glob("*.md"))]:
        left = unrendered(env, tpl.read_text())
        if left:
            name = tpl.relative_to(STUDIES) if tpl.is_relative_to(STUDIES) else tpl.name
            raise SystemExit(f"book: {name}: template syntax inside a string, printed as text: {left[:3]}")
    for tpl in sorted((book / "templates").glob("*.md")):
        page = env.get_template(tpl.name).render(c=ctx, p=ctx.params)
        dest = gen / "notebooks" / "index.md" if tpl.name == "notebooks_index.md" else gen / tpl.name
        dest.write_text(page)
    (gen / PROVENANCE).write_text(provenance.page(root, ctx.boxes.data_line()))
    return gen


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")


#: Sphinx warnings that leave a hole in a page, so the build stops on them: a citation whose key no bibliography
#: resolves renders as an empty span (every one did while the bibliography was a bullet list, which
#: sphinxcontrib-bibtex never resolves a citation against)
FATAL_WARNINGS = ("could not find bibtex key",)


def _jupyter_book(book: Path, builder: str) -> None:
    cmd = [str(Path(sys.executable).with_name("jupyter-book")), "build", str(book), "--quiet", "--builder", builder]
    result = subprocess.run(cmd, capture_output=True, text=True)
    if result.returncode != 0:
        sys.stderr.write(result.stdout[-4000:] + result.stderr[-4000:])
        raise SystemExit(f"book: jupyter-book build --builder {builder} failed ({result.returncode})")
    fatal = [ln for ln in (result.stdout + result.stderr).splitlines() if any(w in ln for w in FATAL_WARNINGS)]
    if fatal:
        sys.stderr.write("\n".join(fatal[:20]) + "\n")
        raise SystemExit(f"book: jupyter-book build --builder {builder}: {len(fatal)} citation(s) left empty")


NO_CHROMIUM = "Chromium was not installed when it was built"


def build_pdf(book: Path, out: Path) -> Path | None:
    """The whole book as one PDF: a single-page HTML build printed by headless Chromium (offline)."""
    chromium = _chromium()
    if chromium is None:
        print(f"book: no PDF, {NO_CHROMIUM} (apt-get install chromium, then dvc repro book)", file=sys.stderr)
        return None
    import tempfile

    from forceest.base import io

    _jupyter_book(book, "singlehtml")
    page = book / "_build" / "singlehtml" / "index.html"
    # print every "Reproduce this" box open: a closed <details> prints as its summary line only
    # and the intro's link to this very PDF is a sentence inside it
    text = page.read_text().replace("<details ", "<details open ")
    page.write_text(PDF_SPAN.sub("<span>This PDF is the book's single-page build.</span>", text))
    pdf = out / PDF_NAME
    with tempfile.TemporaryDirectory() as profile, io.atomic(pdf) as tmp:
        r = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                            "--disable-background-networking", "--disable-component-update", "--disable-sync",
                            f"--user-data-dir={profile}", "--no-pdf-header-footer",
                            "--virtual-time-budget=30000", f"--print-to-pdf={tmp}", page.resolve().as_uri()],
                           capture_output=True, text=True, timeout=600)
        if r.returncode != 0 or not Path(tmp).is_file() or Path(tmp).stat().st_size < 10_000:
            raise SystemExit(f"book: Chromium could not print the PDF ({r.stderr[-500:]})")
    return pdf


def pdf_line(out: Path, pdf: Path | None, why: str = NO_CHROMIUM) -> None:
    """Where no PDF was printed, the intro says so and why instead of linking to a file that is not there."""
    intro = out / INTRO_HTML
    if pdf is None and intro.is_file():
        note = (f'<span id="forceest-pdf"><em>No PDF in this build: {why}</em> '
                "(<code>apt-get install chromium</code>, then <code>dvc repro book</code>).</span>")
        intro.write_text(PDF_SPAN.sub(note, intro.read_text()))


def manifest(book: Path) -> dict:
    """sha256 of every rendered source of the book but the provenance page: what DVC tracks."""
    import hashlib

    files = {}
    for f in sorted(p for p in (book / "generated").rglob("*") if p.is_file()):
        rel = f.relative_to(book).as_posix()
        if f.name != PROVENANCE:
            files[rel] = hashlib.sha256(f.read_bytes()).hexdigest()
    for f in ("_config.yml", "_toc.yml", "bibliography.md", "cli.md", "variants.yaml", "references.bib",
              "_static/forceest.css"):
        if (book / f).is_file():
            files[f] = hashlib.sha256((book / f).read_bytes()).hexdigest()
    return {"not_tracked": [f"generated/{PROVENANCE}", "_build/html", PDF_NAME], "files": files}


def build(root: Path = Path("."), params_file: Path = Path("params.yaml"), pdf: bool = True) -> Path:
    from forceest.base import io

    book = Path(root) / "book"
    built = book / "_build" / "manifest.json"
    built.unlink(missing_ok=True)
    render(root, params_file)
    out = book / "_build" / "html"
    shutil.rmtree(out, ignore_errors=True)  # no page of an earlier build left beside this one's
    _jupyter_book(book, "html")
    if not (out / "index.html").is_file():
        raise SystemExit(f"book: {out}/index.html was not produced")
    pdf_line(out, build_pdf(book, out) if pdf else None, NO_CHROMIUM if pdf else "it was built with --no-pdf")
    problems, _ = links.check(out)
    if problems:
        raise SystemExit("book: broken links or network loads in the built HTML:\n" + "\n".join(map(str, problems)))
    io.write_json(built, manifest(book))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m forceest.book")
    ap.add_argument("action", choices=["build", "render", "links"],
                    help="links: check every local link and network load of the built HTML")
    ap.add_argument("--root", default=".")
    ap.add_argument("--params", default="params.yaml")
    ap.add_argument("--no-pdf", action="store_true", help="skip the PDF (it needs Chromium)")
    args = ap.parse_args(argv)
    if args.action == "links":
        return links.main([str(Path(args.root) / "book" / "_build" / "html")])
    if args.action == "render":
        print(render(Path(args.root), Path(args.params)))
    else:
        print(build(Path(args.root), Path(args.params), pdf=not args.no_pdf))
    return 0
