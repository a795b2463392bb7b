"""README.md and docs/ against the registry (patches/series.*): the variant table they hold is
`scripts/variants.py markdown`'s, and every count of variants, compilers and binaries they
state is the registry's. Reads text only; runs in a second."""
import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import ROOT
from sbvhlib import paths, registry

DOCS = ["README.md"] + sorted(str(p.relative_to(ROOT)) for p in (Path(ROOT) / "docs").glob("*.md"))


def text(doc: str) -> str:
    return (Path(ROOT) / doc).read_text(encoding="utf-8")


def generated_blocks(doc_text: str) -> list[str]:
    """What lies between the begin and end lines of the generated text, lines included."""
    pattern = re.escape(registry.MARKDOWN_BEGIN) + r".*?" + re.escape(registry.MARKDOWN_END) + "\n"
    return re.findall(pattern, doc_text, flags=re.S)


def test_markdown_subcommand_prints_the_registry_table():
    p = subprocess.run([sys.executable, str(paths.SCRIPTS / "variants.py"), "markdown"],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert p.stdout == registry.markdown(registry.load())
    rows = [line.split("|")[1].strip() for line in p.stdout.splitlines() if line.startswith("| ")][1:]
    assert rows == registry.names()


@pytest.mark.parametrize("doc", ["README.md", "docs/variants.md"])
def test_the_variant_table_is_generated(doc):
    """README.md and docs/variants.md each hold the generated table once, as it is now:
    after an edit of patches/series.*, paste `python3 scripts/variants.py markdown` there."""
    blocks = generated_blocks(text(doc))
    assert len(blocks) == 1, f"{doc} should hold the generated variant table once, found {len(blocks)}"
    assert blocks[0] == registry.markdown(registry.load()), \
        f"{doc}'s variant table differs from the registry's: paste `python3 scripts/variants.py markdown`"


@pytest.mark.parametrize("doc", DOCS)
def test_no_other_copy_of_the_variant_table(doc):
    """Outside the generated block no table row starts with a variant's name next to a group."""
    rest = text(doc)
    for block in generated_blocks(rest):
        rest = rest.replace(block, "")
    groups = "|".join(registry.GROUPS)
    copies = [line for line in rest.splitlines()
              if re.match(rf"^\| *({'|'.join(registry.names())}) *\| *({groups}) *\|", line)]
    assert not copies, f"{doc} has a hand-written variant table: {copies[:2]}"


def test_makefile_builds_the_compilers_the_registry_counts():
    m = re.search(r"^COMPILERS \?= (.+)$", text("Makefile"), flags=re.M)
    assert m and tuple(m.group(1).split()) == paths.COMPILERS


# "15 variants", "7 future variants", "14 OpenMP variants", "2 compilers", "30 binaries" (also
# "30 sbvh binaries"), in digits. A count of some other set is written in words.
COUNT = re.compile(r"\b(\d+) (future |OpenMP |`?sbvh`? )?(variants|compilers|binaries)\b")


@pytest.mark.parametrize("doc", DOCS)
def test_counts_of_variants_and_binaries_are_the_registrys(doc):
    n = registry.counts(registry.load())
    expected = {("", "variants"): n["variants"], ("future", "variants"): n["future"],
                ("OpenMP", "variants"): n["openmp"], ("", "compilers"): n["compilers"],
                ("", "binaries"): n["binaries"], ("sbvh", "binaries"): n["binaries"]}
    wrong = []
    for lineno, line in enumerate(text(doc).splitlines(), 1):
        for m in COUNT.finditer(line):
            key = ((m.group(2) or "").strip(" `"), m.group(3))
            if key not in expected:
                wrong.append(f"line {lineno}: '{m.group()}' counts nothing the registry knows")
            elif int(m.group(1)) != expected[key]:
                wrong.append(f"line {lineno}: '{m.group()}', the registry has {expected[key]}")
    assert not wrong, f"{doc}: " + "; ".join(wrong)


def verdict_rows(doc_text: str) -> dict[str, tuple[str, str]]:
    """{claim number: (claim, verdict)} of the first verdict table in a Markdown text."""
    rows = {}
    for line in doc_text.splitlines():
        m = re.match(r"\| (\d+[a-z]?) \| (.+?) \| \*\*(.+?)\*\* \|", line)
        if m and m.group(1) not in rows:
            rows[m.group(1)] = (m.group(2), m.group(3))
    return rows


def test_the_readme_verdicts_are_the_report_s():
    """README's "What the study found" copies REPORT.md's verdict table: it must say what the
    committed report says, claim for claim (regenerate the report, then copy the verdicts)."""
    readme, report = verdict_rows(text("README.md")), verdict_rows(text("results/REPORT.md"))
    assert report, "no verdict table in results/REPORT.md"
    assert readme == report, {k: (readme.get(k), report.get(k)) for k in set(readme) | set(report)
                              if readme.get(k) != report.get(k)}
